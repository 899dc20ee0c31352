use gaitgen::gait_model;

gait_model!("../../../../models/biped4.dh.toml", gravity = [0.0, -9.81, 0.0]);

fn main() {}
