use gaitgen::gait_model;

gait_model!("../../../../models/biped4.urdf", colour = Red);

fn main() {}
