//! The atlas rate: every gait of the grid `--speed 0.3:2.0:0.05 --step-length 0.2:0.8:0.02`
//! (1085 cells) of the paper's problem on biped4, solved and written to disk as `gaitgen atlas`
//! does, on rayon's pool (all cores; `RAYON_NUM_THREADS` sets it). The rate counts every cell,
//! infeasible ones included. Before timing, one run of each schedule prints its QP count: with
//! continuation (warm starts, the cold 16-start multi-start where they fail) and cold (every cell
//! from the 16-start multi-start), the baseline warm starts are measured against.
//!
//! `cargo bench --bench atlas`

use criterion::{criterion_group, criterion_main, Criterion};
use gaitgen::atlas::{self, Axis, Grid, Manifest, SpecFamily, SweepOptions};
use gaitgen::measures::RmsConvention;
use gaitgen::paper::{self, PaperOptions};
use gaitgen::{gait_model, GaitModel};
use std::time::Instant;

gait_model!("models/biped4.urdf");

fn setup() -> (SpecFamily<Biped4>, Grid, Manifest) {
    let axes = vec![
        Axis {
            name: "speed".into(),
            range: "0.3:2.0:0.05".parse().unwrap(),
        },
        Axis {
            name: "step_length".into(),
            range: "0.2:0.8:0.02".parse().unwrap(),
        },
    ];
    let family = SpecFamily {
        model: Biped4,
        spec: paper::biped4_spec(&paper::HUMAN_LIKE, &PaperOptions::default()),
        axes: axes.iter().map(|a| a.name.clone()).collect(),
        setup: paper::measure_setup::<Biped4>(RmsConvention::default()),
    };
    let manifest = Manifest {
        family: "biped4 (bench)".into(),
        axes: axes
            .iter()
            .map(|a| (a.name.clone(), a.range.text.clone()))
            .collect(),
        settings: serde_json::json!({}),
        measures: atlas::GaitFamily::measure_names(&family),
        joints: Biped4::JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        shard: "0/1".into(),
    };
    (family, Grid { axes }, manifest)
}

fn run_once(
    family: &SpecFamily<Biped4>,
    grid: &Grid,
    manifest: &Manifest,
    cold: bool,
) -> atlas::Summary {
    let dir = std::env::temp_dir().join(format!("gaitgen-bench-atlas-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = SweepOptions {
        cold_only: cold,
        ..SweepOptions::default()
    };
    let summary = atlas::run(family, grid, manifest, &opts, &dir, &|_, _| {}).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    summary
}

fn bench(c: &mut Criterion) {
    let (family, grid, manifest) = setup();
    for cold in [false, true] {
        let t0 = Instant::now();
        let s = run_once(&family, &grid, &manifest, cold);
        let secs = t0.elapsed().as_secs_f64();
        eprintln!(
            "{}: {} cells, {} QPs ({:.1} per cell), {} warm, {:?} converged / not / infeasible, \
             {secs:.2} s = {:.0} gaits/min on {} threads",
            if cold { "cold" } else { "continuation" },
            s.cells,
            s.qp_solves,
            s.qp_solves as f64 / s.cells as f64,
            s.warm,
            s.statuses,
            s.cells as f64 / secs * 60.0,
            rayon::current_num_threads()
        );
    }
    let mut g = c.benchmark_group("atlas");
    g.sample_size(10);
    g.bench_function("biped4 1085 cells, continuation", |b| {
        b.iter(|| run_once(&family, &grid, &manifest, false))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
