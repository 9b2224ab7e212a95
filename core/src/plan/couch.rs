//! Couch Moving's abstract side: the couch is a point mass walking the maze's
//! path through every corner (reference §2.2), in world units.

use rand::RngExt;

use super::{PlanError, PlanFamily, StateLayout, validate_points};
use crate::env::couch::{GRID, Maze, UNIT, cell_to_world, to_cell};

/// The high-level state: the couch's offset-corrected position.
pub fn layout() -> StateLayout {
    let half = GRID as f32 / 2.0 * UNIT;
    StateLayout { names: vec!["x", "y"], agent_dims: 2, low: vec![-half; 2], high: vec![half; 2] }
}

/// Walks from `from` to `to` in steps of one cell (the reference's 0.01), `from` excluded.
fn walk(from: [f32; 2], to: [f32; 2], out: &mut Vec<Vec<f32>>) -> Result<(), PlanError> {
    let gap = [to[0] - from[0], to[1] - from[1]];
    let len = (gap[0] * gap[0] + gap[1] * gap[1]).sqrt();
    let n = (len / UNIT).ceil().max(1.0) as usize;
    if out.len() + n > super::MAX_PLAN_POINTS {
        return Err(PlanError::TooLong { len: out.len() + n });
    }
    for i in 1..=n {
        let s = i as f32 / n as f32;
        out.push(vec![from[0] + gap[0] * s, from[1] + gap[1] * s]);
    }
    Ok(())
}

/// The heuristic plan from `at` (world units): join the maze path at its nearest point and walk
/// every remaining corner to the end. From the start, this is the reference's full path.
pub fn heuristic(maze: &Maze, at: [f32; 2]) -> Result<Vec<Vec<f32>>, PlanError> {
    walk_through(at, &waypoints(maze, at))
}

/// The waypoints of the heuristic from `at`: where it joins the path, then every corner ahead.
fn waypoints(maze: &Maze, at: [f32; 2]) -> Vec<[f32; 2]> {
    let mut corners = vec![cell_to_world(maze.start())];
    corners.extend(maze.path[1..].iter().map(|&c| cell_to_world(c)));
    // The nearest point on the path polyline (the later one on ties), and the segment it lies on.
    let (mut best, mut seg, mut near) = (f32::INFINITY, 0, corners[0]);
    for i in 0..corners.len() - 1 {
        let (a, b) = (corners[i], corners[i + 1]);
        let ab = [b[0] - a[0], b[1] - a[1]];
        let l2 = (ab[0] * ab[0] + ab[1] * ab[1]).max(1e-12);
        let s = (((at[0] - a[0]) * ab[0] + (at[1] - a[1]) * ab[1]) / l2).clamp(0.0, 1.0);
        let p = [a[0] + ab[0] * s, a[1] + ab[1] * s];
        let d = ((p[0] - at[0]).powi(2) + (p[1] - at[1]).powi(2)).sqrt();
        if d <= best + 1e-6 {
            (best, seg, near) = (d, i, p);
        }
    }
    std::iter::once(near).chain(corners[seg + 1..].iter().copied()).collect()
}

/// The plan that starts at `at` and walks through `points` in one-cell steps.
fn walk_through(at: [f32; 2], points: &[[f32; 2]]) -> Result<Vec<Vec<f32>>, PlanError> {
    let mut out = vec![at.to_vec()];
    let mut from = at;
    for &p in points {
        walk(from, p, &mut out)?;
        from = p;
    }
    Ok(out)
}

/// A plan of a non-heuristic `family` from `at` (not in the reference; issue 32's plan shapes),
/// through the heuristic's corners reshaped inside the free cells around them: `line` hugs one
/// side of the corridors (all corners shifted by up to a quarter cell), `bend` cuts every corner
/// (a chamfer from half to one cell before it to as far after), `arc` (held out) rounds every
/// corner (a quadratic arc of that size). The plan still ends on the maze's last cell. `draw`
/// seeds the shape.
pub fn drawn(maze: &Maze, at: [f32; 2], family: PlanFamily, draw: u64) -> Result<Vec<Vec<f32>>, PlanError> {
    let mut rng = crate::rng(draw ^ (family as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    let points = waypoints(maze, at);
    let n = points.len();
    let unit_dir = |a: [f32; 2], b: [f32; 2]| {
        let d = [b[0] - a[0], b[1] - a[1]];
        let l = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-9);
        [d[0] / l, d[1] / l]
    };
    let shaped: Vec<[f32; 2]> = match family {
        PlanFamily::Heuristic => points,
        PlanFamily::Line => {
            let q = 0.25 * UNIT;
            let off = [rng.random_range(-q..=q), rng.random_range(-q..=q)];
            (0..n).map(|i| if i + 1 < n { [points[i][0] + off[0], points[i][1] + off[1]] } else { points[i] }).collect()
        }
        PlanFamily::Bend | PlanFamily::Arc => {
            let mut out = vec![points[0]];
            for i in 1..n {
                if i + 1 == n {
                    out.push(points[i]);
                    break;
                }
                let (prev, c, next) = (points[i - 1], points[i], points[i + 1]);
                let (u1, u2) = (unit_dir(prev, c), unit_dir(c, next));
                let r = rng.random_range(0.5f32..=1.0) * UNIT;
                let (a, b) = ([c[0] - u1[0] * r, c[1] - u1[1] * r], [c[0] + u2[0] * r, c[1] + u2[1] * r]);
                if family == PlanFamily::Bend {
                    out.extend([a, b]);
                } else {
                    for k in 0..=4 {
                        let t = k as f32 / 4.0;
                        let w = [(1.0 - t) * (1.0 - t), 2.0 * t * (1.0 - t), t * t];
                        out.push([w[0] * a[0] + w[1] * c[0] + w[2] * b[0], w[0] * a[1] + w[1] * c[1] + w[2] * b[1]]);
                    }
                }
            }
            out
        }
    };
    walk_through(at, &shaped)
}

/// A person's sketch (world units) walked in one-cell steps of arc length, so that the stroke's
/// speed does not change the plan; every sketched point must lie in a free cell.
pub fn from_sketch(maze: &Maze, sketch: &[[f32; 2]]) -> Result<Vec<Vec<f32>>, PlanError> {
    let l = layout();
    validate_points(sketch, 2, &l.low, &l.high)?;
    for (index, p) in sketch.iter().enumerate() {
        let c = to_cell(*p);
        if !maze.is_free(c[0].round() as i32, c[1].round() as i32) {
            return Err(PlanError::InWall { index });
        }
    }
    let mut out = vec![sketch[0].to_vec()];
    for p in super::arc_length_points(sketch, UNIT) {
        if out.len() >= super::MAX_PLAN_POINTS {
            return Err(PlanError::TooLong { len: out.len() + 1 });
        }
        out.push(p.to_vec());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::couch::MazeConfig;

    fn maze() -> Maze {
        Maze::generate(&MazeConfig { corners: 3, min_len: 12, max_len: 19 }, 3)
    }

    #[test]
    fn the_plan_walks_every_corner_in_one_cell_steps_through_free_cells() {
        let m = maze();
        let start = cell_to_world(m.start());
        let plan = heuristic(&m, start).unwrap();
        assert_eq!(plan[0], start.to_vec());
        assert_eq!(plan.last().unwrap(), &cell_to_world(*m.path.last().unwrap()).to_vec());
        for w in plan.windows(2) {
            let step = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
            assert!(step <= UNIT * 1.001, "step {step}");
        }
        for p in &plan {
            let c = to_cell([p[0], p[1]]);
            assert!(m.is_free(c[0].round() as i32, c[1].round() as i32), "{p:?} is in a wall");
        }
        for &corner in &m.path[1..] {
            let c = cell_to_world(corner);
            assert!(plan.iter().any(|p| (p[0] - c[0]).abs() + (p[1] - c[1]).abs() < 1e-5));
        }
    }

    #[test]
    fn every_family_stays_in_free_cells_and_ends_where_the_heuristic_does() {
        for seed in 0..16 {
            let m = Maze::generate(&MazeConfig { corners: 4, min_len: 12, max_len: 19 }, seed);
            let start = cell_to_world(m.start());
            let end = heuristic(&m, start).unwrap().last().unwrap().clone();
            for family in PlanFamily::ALL {
                let plan = drawn(&m, start, family, seed).unwrap();
                let last = plan.last().unwrap();
                assert!((last[0] - end[0]).abs() + (last[1] - end[1]).abs() < 1e-5, "{family}: {last:?} vs {end:?}");
                for p in &plan {
                    let c = to_cell([p[0], p[1]]);
                    assert!(
                        m.is_free(c[0].round() as i32, c[1].round() as i32),
                        "{family} seed {seed}: {p:?} in a wall"
                    );
                }
            }
        }
    }

    #[test]
    fn replanning_joins_the_path_ahead_and_sketches_refuse_walls() {
        let m = maze();
        let mid = cell_to_world(m.chambers[1]);
        let plan = heuristic(&m, [mid[0] + 0.004, mid[1] + 0.004]).unwrap();
        assert!(plan.len() > 3);
        assert_eq!(plan.last().unwrap(), &cell_to_world(*m.path.last().unwrap()).to_vec());
        let wall = (0..GRID).flat_map(|y| (0..GRID).map(move |x| [x, y])).find(|&[x, y]| m.is_wall(x, y)).unwrap();
        let err = from_sketch(&m, &[mid, cell_to_world(wall)]).unwrap_err();
        assert_eq!(err, PlanError::InWall { index: 1 });
        assert!(err.to_string().contains("wall"));
        assert!(from_sketch(&m, &[mid, [mid[0] + 0.01, mid[1]]]).is_ok());
        // A slow stroke (a point every third of a cell) along the maze's first corridor dreams the
        // plan of the fast one (its two ends).
        let path = heuristic(&m, cell_to_world(m.start())).unwrap();
        // (The plan's first point repeats: it joins the path where it starts.)
        let p = |i: usize| [path[i + 1][0], path[i + 1][1]];
        let dir = |i: usize| [p(i + 1)[0] - p(i)[0], p(i + 1)[1] - p(i)[1]];
        let k = (1..path.len() - 2)
            .take_while(|&i| (dir(i)[0] - dir(0)[0]).abs() + (dir(i)[1] - dir(0)[1]).abs() < 1e-6)
            .count()
            .min(8);
        assert!(k >= 3, "the first corridor is {k} cells");
        let slow: Vec<[f32; 2]> = (0..=3 * k)
            .map(|j| {
                let t = j as f32 / (3 * k) as f32;
                [p(0)[0] + (p(k)[0] - p(0)[0]) * t, p(0)[1] + (p(k)[1] - p(0)[1]) * t]
            })
            .collect();
        let (a, b) = (from_sketch(&m, &[p(0), p(k)]).unwrap(), from_sketch(&m, &slow).unwrap());
        assert_eq!(a.len(), k + 1);
        assert_eq!(a.len(), b.len());
        assert!(a.iter().zip(&b).all(|(p, q)| (p[0] - q[0]).abs() + (p[1] - q[1]).abs() < 1e-5), "{a:?} vs {b:?}");
        assert_eq!(from_sketch(&m, &[]).unwrap_err(), PlanError::Empty);
        assert!(matches!(from_sketch(&m, &[[f32::NAN, 0.0]]), Err(PlanError::NonFinite { .. })));
    }
}
