//! The generated methods of `GaitModel`, one entry each: name, doc, what the method takes and
//! returns, and which of the program's nodes it computes. Everything else (the plan of bodies,
//! their emission, the trait impl) is derived from this table; a new method is an entry here
//! and its declaration in the trait (`gaitgen-model`).

use crate::algo::{Jacobians, LaneJacobians, Program};
use crate::sym::Id;
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// What a method takes after `&self`.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Takes {
    /// `(q, qd, qdd)`.
    State,
    /// `q` alone.
    Q,
    /// A frame index and `q`: one body per frame, the method a `match` on the index.
    FrameQ,
}

/// What a method (or one frame's arm of it) computes, from the program's nodes.
pub enum Value<'p> {
    /// An array of nodes.
    Array(Vec<Id>),
    /// A matrix of nodes, by rows.
    Matrix(Vec<Vec<Id>>),
    /// A value and its Jacobians along q, qd, qdd, returned as the struct `ty` of the facade
    /// whose fields are `fields` (the value's, then the three Jacobians').
    Derivatives {
        ty: &'static str,
        fields: [&'static str; 4],
        value: &'p [Id],
        jac: &'p Jacobians,
        /// The Jacobians along q and qd (and qdd) in lanes, which the fused code computes.
        lanes: Option<&'p LaneJacobians>,
    },
}

/// One generated method.
pub struct Def {
    pub name: &'static str,
    /// The doc comment's first paragraph (the operation counts follow).
    pub summary: &'static str,
    pub takes: Takes,
    /// The return type, for the facade's path and the number of joints.
    pub ret: fn(&TokenStream, &Literal) -> TokenStream,
    /// What it computes (for a frame method, the arm of frame `k`).
    pub value: for<'p> fn(&'p Program, usize) -> Value<'p>,
}

impl Def {
    /// Whether the method has one body per frame.
    pub fn per_frame(&self) -> bool {
        self.takes == Takes::FrameQ
    }
}

fn v3(ids: &[Id; 3]) -> Value<'_> {
    Value::Array(ids.to_vec())
}

/// The generated methods, in the order of the trait.
pub const METHODS: [Def; 13] = [
    Def {
        name: "rnea",
        summary: "Inverse dynamics: the unrolled Newton-Euler recursions (eqs 5-7).",
        takes: Takes::State,
        ret: |_, n| quote!([f64; #n]),
        value: |p, _| Value::Array(p.tau.clone()),
    },
    Def {
        name: "rnea_derivatives",
        summary: "Torques and their exact Jacobians w.r.t. q, qd, qdd.",
        takes: Takes::State,
        ret: |krate, n| quote!(#krate::RneaDerivatives<#n>),
        value: |p, _| Value::Derivatives {
            ty: "RneaDerivatives",
            fields: ["tau", "dtau_dq", "dtau_dqd", "dtau_dqdd"],
            value: &p.tau,
            jac: &p.tau_jac,
            lanes: p.tau_lanes.as_ref(),
        },
    },
    Def {
        name: "mass_matrix",
        summary: "Joint-space mass matrix M(q) = d tau / d qdd.",
        takes: Takes::Q,
        ret: |_, n| quote!([[f64; #n]; #n]),
        value: |p, _| Value::Matrix(p.tau_jac.dqdd.clone()),
    },
    Def {
        name: "frame_position",
        summary: "World position of a frame (largest arm's count below).",
        takes: Takes::FrameQ,
        ret: |_, _| quote!([f64; 3]),
        value: |p, k| v3(&p.frame_pos[k]),
    },
    Def {
        name: "frame_jacobian",
        summary: "Jacobian d position / d q of a frame (largest arm's count below).",
        takes: Takes::FrameQ,
        ret: |_, n| quote!([[f64; #n]; 3]),
        value: |p, k| Value::Matrix(p.frame_jac[k].clone()),
    },
    Def {
        name: "frame_rotation",
        summary: "Rotation `root_R_frame` of a frame (largest arm's count below).",
        takes: Takes::FrameQ,
        ret: |_, _| quote!([[f64; 3]; 3]),
        value: |p, k| Value::Matrix(p.frame_rot[k].iter().map(|r| r.to_vec()).collect()),
    },
    Def {
        name: "frame_angular_jacobian",
        summary: "Angular Jacobian of a frame, `omega = J qd` in root axes (largest arm's count \
                  below).",
        takes: Takes::FrameQ,
        ret: |_, n| quote!([[f64; #n]; 3]),
        value: |p, k| Value::Matrix(p.frame_ang_jac[k].clone()),
    },
    Def {
        name: "com",
        summary: "Centre of mass of the moving bodies, root frame.",
        takes: Takes::Q,
        ret: |_, _| quote!([f64; 3]),
        value: |p, _| v3(&p.com),
    },
    Def {
        name: "gcom",
        summary: "Ground projection of the centre of mass (eq 11).",
        takes: Takes::Q,
        ret: |_, _| quote!([f64; 3]),
        value: |p, _| v3(&p.gcom),
    },
    Def {
        name: "zmp",
        summary: "Zero-moment point on the ground plane (eq 10 with rotational inertia).",
        takes: Takes::State,
        ret: |_, _| quote!([f64; 3]),
        value: |p, _| v3(&p.zmp),
    },
    Def {
        name: "zmp_derivatives",
        summary: "ZMP and its exact Jacobians w.r.t. q, qd, qdd.",
        takes: Takes::State,
        ret: |krate, n| quote!(#krate::ZmpDerivatives<#n>),
        value: |p, _| Value::Derivatives {
            ty: "ZmpDerivatives",
            fields: ["zmp", "dzmp_dq", "dzmp_dqd", "dzmp_dqdd"],
            value: &p.zmp,
            jac: &p.zmp_jac,
            lanes: p.zmp_lanes.as_ref(),
        },
    },
    Def {
        name: "support_force",
        summary: "Support force: what the stance foot transmits to the moving bodies, root frame.",
        takes: Takes::State,
        ret: |_, _| quote!([f64; 3]),
        value: |p, _| v3(&p.support_force),
    },
    Def {
        name: "support_force_derivatives",
        summary: "Support force and its exact Jacobians w.r.t. q, qd, qdd.",
        takes: Takes::State,
        ret: |krate, n| quote!(#krate::ForceDerivatives<#n>),
        value: |p, _| Value::Derivatives {
            ty: "ForceDerivatives",
            fields: ["force", "dforce_dq", "dforce_dqd", "dforce_dqdd"],
            value: &p.support_force,
            jac: &p.support_force_jac,
            lanes: None,
        },
    },
];
