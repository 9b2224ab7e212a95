//! The `tr2` command-line tool (and, later, the workbench server): a thin shell over `tr2-core`.

pub mod bench;
pub mod cli;
pub mod train;
