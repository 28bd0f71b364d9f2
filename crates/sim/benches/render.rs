//! Rendering speed in the real 10-room ProcTHOR house and generation time per house.
//! Run: `cargo bench -p oon-sim` (needs `scripts/fetch-assets.sh` and `../shared/data`).
//! Each row prints frames per second (`item/s`) under its times. `render` is the rasteriser
//! the simulator uses; `ray_cast`, the per-pixel BVH ray caster it is tested against, is the
//! baseline measured in the same run. The 640×480 rows against 320×240 show how cost follows pixel
//! count (4×).

use std::sync::OnceLock;

use glam::Vec2;
use oon_config::{AssetHome, Config};
use oon_geom::PinholeIntrinsics;
use oon_sim::procthor::import_house;
use oon_sim::{HouseGenerator, HousePriors, Renderer, camera_pose};

struct Fixture {
    priors: HousePriors,
    renderer: Renderer,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let home = AssetHome::resolve(None);
        let priors = HousePriors::from_home(&home).unwrap_or_else(|e| panic!("{e}"));
        let house = import_house(
            &oon_config::data_dir().join("procthor-houses/procthor_train_1.json"),
            &priors.assets,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let robot = Config::default().robot;
        let renderer = Renderer::new(&house, &robot);
        Fixture { priors, renderer }
    })
}

fn main() {
    fixture();
    divan::main();
}

/// One frame from the middle of the living room, looking across it.
#[divan::bench(args = [(320, 240), (640, 480)], sample_count = 30)]
fn render(b: divan::Bencher, (w, h): (u32, u32)) {
    let f = fixture();
    let robot = Config::default().robot;
    let k = PinholeIntrinsics::from_hfov(w, h, robot.hfov_deg);
    let pose = camera_pose(Vec2::new(12.0, 7.0), 3.0, robot.camera_height_m);
    b.counter(divan::counter::ItemsCount::new(1usize))
        .bench(|| f.renderer.render(&k, &pose));
}

/// The same frame by the reference ray caster.
#[divan::bench(args = [(320, 240), (640, 480)], sample_count = 30)]
fn ray_cast(b: divan::Bencher, (w, h): (u32, u32)) {
    let f = fixture();
    let robot = Config::default().robot;
    let k = PinholeIntrinsics::from_hfov(w, h, robot.hfov_deg);
    let pose = camera_pose(Vec2::new(12.0, 7.0), 3.0, robot.camera_height_m);
    b.counter(divan::counter::ItemsCount::new(1usize))
        .bench(|| f.renderer.ray_cast(&k, &pose));
}

/// Generating a furnished 10-room house.
#[divan::bench(sample_count = 10)]
fn generate_10_rooms(b: divan::Bencher) {
    let f = fixture();
    let cfg = Config::default().house;
    let mut seed = 0;
    b.bench_local(|| {
        seed += 1;
        HouseGenerator::new(&cfg, &f.priors)
            .generate(seed, Some(10))
            .unwrap_or_else(|e| panic!("{e}"))
    });
}
