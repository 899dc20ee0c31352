// An enforced CoordinateCouplerConstraint (the knee of OpenSim's leg6dof9musc) is named.
// The model file is resolved from the trybuild crate in target/tests/trybuild/gaitgen.
use gaitgen::gait_model;

gait_model!("../../../../models/opensim/leg6dof9musc.osim");

fn main() {}
