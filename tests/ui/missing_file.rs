use gaitgen::gait_model;

gait_model!("../../../../tests/ui/models/does_not_exist.urdf");

fn main() {}
