use gaitgen::gait_model;

gait_model!("../../../../models/biped4.urdf", gravity = [0.0, -9.81]);

fn main() {}
