//! The `tr2` command-line tool and the workbench server: a thin shell over `tr2-core`.

pub mod bench;
pub mod cli;
pub mod http;
pub mod jobs;
pub mod registry;
pub mod report;
pub mod train;
pub mod webbuild;
pub mod ws;
