// The analytical derivatives asked for on a model whose knee follows its coordinate along a
// spline: the error points at the option and names the joint.
use gaitgen::gait_model;

gait_model!(
    "../../../../models/opensim/gait2392_subject01.osim",
    derivatives = "analytical"
);

fn main() {}
