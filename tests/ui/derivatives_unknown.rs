use gaitgen::gait_model;

gait_model!("../../../../models/biped4.urdf", derivatives = "reverse");

fn main() {}
