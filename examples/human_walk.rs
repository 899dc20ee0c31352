//! One step of the bundled 3D human (`models/human.urdf`, 15 joints, rooted at its pelvis as
//! published humanoids are), stood on its left sole and optimised at the paper's human-like speed
//! and step length (`models/human.gait.toml`), with the 3D measures and figures.
//!
//! ```text
//! cargo run --release --example human_walk                      # figures in target/human_walk/
//! cargo run --release --example human_walk -- --json step.json  # the summary elsewhere
//! cargo run --release --example human_walk -- --help
//! ```

use gaitgen::cli::{self, Defaults};
use gaitgen::gait_model;

// The pelvis-rooted URDF, re-rooted at the stance sole: q keeps every joint's URDF meaning.
gait_model!("models/human.urdf", name = Human, root = "left_sole");

fn main() {
    // The bundled files by absolute path, so that the example runs from any folder.
    let root = env!("CARGO_MANIFEST_DIR");
    cli::run_with::<Human, 15>(Defaults {
        spec: Some(format!("{root}/models/human.gait.toml").into()),
        out: Some(format!("{root}/target/human_walk").into()),
        ..Defaults::default()
    });
}
