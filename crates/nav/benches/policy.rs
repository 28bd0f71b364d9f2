//! Decision time of the MDP policy (rule 2 and rule 3, commonsense answer excluded) with 500
//! carriers and 100 candidates, path lengths read from a geodesic distance field over a
//! 20 m × 20 m grid at 5 cm. Run: `cargo bench -p oon-nav`. `geodesic_field`, the baseline
//! measured in the same run, is computing that field once from the robot's cell, which the
//! loop does once per move (not per decision).

use glam::Vec2;
use oon_config::NavConfig;
use oon_geom::OccupancyGrid;
use oon_geom::grid::CellState;
use oon_geom::plan::GeodesicField;
use oon_nav::policy::{CarrierPicker, PathLengths};
use oon_nav::{Candidate, MdpState, Policy};

const CARRIERS: u32 = 500;

fn grid() -> OccupancyGrid {
    let mut g = OccupancyGrid::new(Vec2::ZERO, 0.05, 400, 400, CellState::Free);
    // A few walls with doors, so paths bend.
    for k in 1..4 {
        let x = k as f32 * 5.0;
        g.mark_segment(
            Vec2::new(x, 0.0),
            Vec2::new(x, 9.0),
            0.05,
            CellState::Occupied,
        );
        g.mark_segment(
            Vec2::new(x, 10.0),
            Vec2::new(x, 20.0),
            0.05,
            CellState::Occupied,
        );
    }
    g
}

/// Object `i` stands at a fixed pseudo-random free spot.
fn spot(i: u32) -> Vec2 {
    let h = (i.wrapping_mul(2_654_435_761) >> 8) as f32 / (1u32 << 24) as f32;
    let k = (i.wrapping_mul(40_503) % 997) as f32 / 997.0;
    Vec2::new(0.5 + 19.0 * h, 0.5 + 19.0 * k)
}

struct FieldPaths<'a> {
    grid: &'a OccupancyGrid,
    field: &'a GeodesicField,
}

impl PathLengths for FieldPaths<'_> {
    fn path_length_m(&self, _from: Vec2, object: u32) -> Option<f32> {
        let c = self.grid.cell_at(spot(object))?;
        self.field
            .reachable(c)
            .then(|| self.field.distance_m(c) as f32)
    }
}

struct First;
impl CarrierPicker for First {
    fn pick(&mut self, carriers: &[u32]) -> Option<u32> {
        carriers.first().copied()
    }
}

fn main() {
    divan::main();
}

fn setup(candidates: u32) -> (OccupancyGrid, GeodesicField, MdpState) {
    let g = grid();
    let start = g.cell_at(Vec2::new(1.0, 1.0)).expect("on grid");
    let field = GeodesicField::new(&g, start);
    let cands = (0..candidates)
        .map(|i| Candidate {
            object: CARRIERS + i,
            carrier: i % CARRIERS,
            similarity: 0.5 + 0.4 * (i % 7) as f32 / 7.0,
            mean_depth_m: 1.0 + (i % 5) as f32,
        })
        .collect();
    let s = MdpState::initial(Vec2::new(1.0, 1.0), 0..CARRIERS, cands);
    (g, field, s)
}

/// Rule 2: rank 100 candidates on 500 carriers.
#[divan::bench]
fn decide_goto(b: divan::Bencher) {
    let (g, field, s) = setup(100);
    let policy = Policy::new(&NavConfig::default());
    let paths = FieldPaths {
        grid: &g,
        field: &field,
    };
    b.bench(|| policy.act(&s, &paths, &mut First));
}

/// Rule 3: no candidate; 500 carriers checked for reachability, the pick validated.
#[divan::bench]
fn decide_explore(b: divan::Bencher) {
    let (g, field, s) = setup(0);
    let policy = Policy::new(&NavConfig::default());
    let paths = FieldPaths {
        grid: &g,
        field: &field,
    };
    b.bench(|| policy.act(&s, &paths, &mut First));
}

/// Baseline: the geodesic field from the robot's cell.
#[divan::bench(sample_count = 20)]
fn geodesic_field(b: divan::Bencher) {
    let g = grid();
    let start = g.cell_at(Vec2::new(1.0, 1.0)).expect("on grid");
    b.bench(|| GeodesicField::new(&g, start));
}
