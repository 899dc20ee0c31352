//! The model's items: what each function computes ([`Plan`]), their bodies ([`bodies`]), and
//! the struct, its constants and its `GaitModel` implementation around them ([`items`]).

use super::{
    array, constants, flatten, frame_match, jac_ids, jacobian_matrices, lane_ids, matrix,
    trait_methods, tree, Bodies, Emitter, Outputs,
};
use crate::algo::{Jacobians, LaneJacobians, Program};
use crate::emit::fusion::Context;
use crate::emit::names::literal;
use crate::emit::parts::{Arith, Body, Outs};
use crate::sym::Id;
use proc_macro2::{Ident, Literal, TokenStream};
use quote::quote;

/// Emits the model struct, its constants and its `GaitModel` implementation.
pub fn model(
    p: &Program,
    ty: &Ident,
    krate: &TokenStream,
    fused: bool,
) -> syn::Result<TokenStream> {
    let plan = Plan::new(p, fused);
    let (mut all_scalars, mut all_lanes) = (Vec::new(), Vec::new());
    for b in plan.all() {
        all_scalars.extend(&b.scalars);
        all_lanes.extend(&b.lanes);
    }
    let ariths: &[Arith] = if fused {
        &[Arith::Portable, Arith::Fused]
    } else {
        &[Arith::Portable]
    };
    let e = Emitter {
        g: &p.graph,
        lg: &p.lanes,
        ctx: Context::new(&p.graph, &p.lanes, &all_scalars, &all_lanes, krate),
        dof: p.tree.dof(),
        ariths,
    };
    let bodies = bodies(&e, p, plan, krate);
    items(p, ty, krate, &bodies, fused)
}

/// What each function of the model computes, in the order the fusion context sees them.
struct Plan {
    rnea: Outputs,
    rnea_d: Outputs,
    mass: Outputs,
    com: Outputs,
    gcom: Outputs,
    zmp: Outputs,
    zmp_d: Outputs,
    /// The fused lane bodies of the two Jacobians that have them.
    rnea_d_lanes: Option<Outputs>,
    zmp_d_lanes: Option<Outputs>,
    /// One per frame.
    frame_pos: Vec<Outputs>,
    frame_jac: Vec<Outputs>,
    frame_rot: Vec<Outputs>,
    frame_ang: Vec<Outputs>,
    force: Outputs,
    force_d: Outputs,
}

impl Plan {
    fn new(p: &Program, fused: bool) -> Plan {
        let jac_body = |values: &[Id], jac: &Jacobians| {
            Outputs::scalar([values.to_vec(), jac_ids(jac)].concat())
        };
        // The fused (AVX2) code of a Jacobian along q, qd and qdd carries four derivatives to
        // a register: a quarter of the instructions, in three independent chains (one per input
        // family) that the CPU overlaps. Measured on biped4, `rnea_derivatives` 107 -> 93 ns and
        // `zmp_derivatives` 128 -> 99 ns. A single family (the mass matrix, frame Jacobians) is
        // one chain of dependent vector operations, slower than its scalar columns side by side
        // (`mass_matrix` 26 -> 45 ns), and so is the portable code on arrays of lanes
        // (`rnea_derivatives` 127 -> 151 ns): those stay scalar.
        // d tau / d qdd stays scalar there too, bit-identical to `mass_matrix` (3 ns more than
        // in lanes, measured).
        let lanes_body = |values: &[Id], jac: &Jacobians, lanes: &Option<LaneJacobians>| {
            let lanes = lanes.as_ref().filter(|_| fused)?;
            let scalar_dqdd = match lanes.dqdd {
                Some(_) => Vec::new(),
                None => flatten(&jac.dqdd),
            };
            Some(Outputs {
                scalars: [values.to_vec(), scalar_dqdd].concat(),
                lanes: lane_ids(lanes),
            })
        };
        let per_frame = |frames: usize, rows: &dyn Fn(usize) -> Vec<Id>| {
            (0..frames)
                .map(|k| Outputs::scalar(rows(k)))
                .collect::<Vec<_>>()
        };
        Plan {
            rnea: Outputs::scalar(p.tau.clone()),
            rnea_d: jac_body(&p.tau, &p.tau_jac),
            mass: Outputs::scalar(flatten(&p.tau_jac.dqdd)),
            com: Outputs::scalar(p.com.to_vec()),
            gcom: Outputs::scalar(p.gcom.to_vec()),
            zmp: Outputs::scalar(p.zmp.to_vec()),
            zmp_d: jac_body(&p.zmp, &p.zmp_jac),
            rnea_d_lanes: lanes_body(&p.tau, &p.tau_jac, &p.tau_lanes),
            zmp_d_lanes: lanes_body(&p.zmp, &p.zmp_jac, &p.zmp_lanes),
            frame_pos: per_frame(p.frame_pos.len(), &|k| p.frame_pos[k].to_vec()),
            frame_jac: per_frame(p.frame_jac.len(), &|k| flatten(&p.frame_jac[k])),
            frame_rot: per_frame(p.frame_rot.len(), &|k| {
                p.frame_rot[k].iter().flatten().copied().collect()
            }),
            frame_ang: per_frame(p.frame_ang_jac.len(), &|k| flatten(&p.frame_ang_jac[k])),
            force: Outputs::scalar(p.support_force.to_vec()),
            force_d: jac_body(&p.support_force, &p.support_force_jac),
        }
    }

    /// The outputs the fusion context decides on, in its order (the support force's bodies are
    /// emitted with those decisions and are not among them).
    fn all(&self) -> impl Iterator<Item = &Outputs> {
        [
            &self.rnea,
            &self.rnea_d,
            &self.mass,
            &self.com,
            &self.gcom,
            &self.zmp,
            &self.zmp_d,
        ]
        .into_iter()
        .chain(self.rnea_d_lanes.iter().chain(&self.zmp_d_lanes))
        .chain(&self.frame_pos)
        .chain(&self.frame_jac)
        .chain(&self.frame_rot)
        .chain(&self.frame_ang)
    }
}

/// Every function's body, emitted by `e`.
fn bodies(e: &Emitter, p: &Program, mut plan: Plan, krate: &TokenStream) -> Bodies {
    let (dof, ariths) = (e.dof, e.ariths);
    let rnea = e.body(&plan.rnea, "rnea", ariths, &|o| array(o, &p.tau));
    let rnea_d_ret = |o: &Outs, lanes: Option<&LaneJacobians>| {
        let tau = array(o, &p.tau);
        let [dq, dqd, dqdd] = jacobian_matrices(o, &p.tau_jac, lanes, dof);
        quote!(#krate::RneaDerivatives { tau: #tau, dtau_dq: #dq, dtau_dqd: #dqd, dtau_dqdd: #dqdd })
    };
    let (rnea_d, rnea_d_lanes) = e.jacobian(
        "rnea_derivatives",
        &plan.rnea_d,
        plan.rnea_d_lanes.take(),
        p.tau_lanes.as_ref(),
        &rnea_d_ret,
    );
    let mass = e.body(&plan.mass, "mass_matrix", ariths, &|o| {
        matrix(o, &p.tau_jac.dqdd)
    });
    let com = e.body(&plan.com, "com", ariths, &|o| array(o, &p.com));
    let gcom = e.body(&plan.gcom, "gcom", ariths, &|o| array(o, &p.gcom));
    let zmp = e.body(&plan.zmp, "zmp", ariths, &|o| array(o, &p.zmp));
    let zmp_d_ret = |o: &Outs, lanes: Option<&LaneJacobians>| {
        let z = array(o, &p.zmp);
        let [dq, dqd, dqdd] = jacobian_matrices(o, &p.zmp_jac, lanes, dof);
        quote!(#krate::ZmpDerivatives { zmp: #z, dzmp_dq: #dq, dzmp_dqd: #dqd, dzmp_dqdd: #dqdd })
    };
    let (zmp_d, zmp_d_lanes) = e.jacobian(
        "zmp_derivatives",
        &plan.zmp_d,
        plan.zmp_d_lanes.take(),
        p.zmp_lanes.as_ref(),
        &zmp_d_ret,
    );
    let force = e.body(&plan.force, "support_force", ariths, &|o| {
        array(o, &p.support_force)
    });
    let force_d = e.body(&plan.force_d, "support_force_derivatives", ariths, &|o| {
        let f = array(o, &p.support_force);
        let [dq, dqd, dqdd] = jacobian_matrices(o, &p.support_force_jac, None, dof);
        quote!(#krate::ForceDerivatives { force: #f, dforce_dq: #dq, dforce_dqd: #dqd, dforce_dqdd: #dqdd })
    });
    let [frame_pos, frame_jac, frame_rot, frame_ang] = frame_bodies(e, p, &plan, krate);
    Bodies {
        rnea,
        rnea_d,
        rnea_d_lanes,
        mass,
        frame_pos,
        frame_jac,
        frame_rot,
        frame_ang,
        com,
        gcom,
        zmp,
        zmp_d,
        zmp_d_lanes,
        force,
        force_d,
    }
}

/// The four frame functions, each a `match` on the frame index with one straight-line arm per
/// frame: positions, Jacobians, rotations, angular Jacobians.
fn frame_bodies(e: &Emitter, p: &Program, plan: &Plan, krate: &TokenStream) -> [Body; 4] {
    let n = Literal::usize_unsuffixed(e.dof);
    let name = &p.tree.name;
    let n_frames = p.tree.frames.len();
    let panic_msg = format!("frame index {{}} out of range: `{name}` has {n_frames} frames");
    let frame_fn = |fname: &str,
                    outs: &[Outputs],
                    ret_ty: TokenStream,
                    ret: &dyn Fn(&Outs, usize) -> TokenStream| {
        let arms = outs
            .iter()
            .enumerate()
            .map(|(k, b)| e.body(b, &format!("{fname}_{k}"), e.ariths, &|o| ret(o, k)))
            .collect();
        frame_match(krate, fname, arms, &ret_ty, &n, &panic_msg, e.ariths)
    };
    [
        frame_fn(
            "frame_position",
            &plan.frame_pos,
            quote!([f64; 3]),
            &|o, k| array(o, &p.frame_pos[k]),
        ),
        frame_fn(
            "frame_jacobian",
            &plan.frame_jac,
            quote!([[f64; #n]; 3]),
            &|o, k| matrix(o, &p.frame_jac[k]),
        ),
        frame_fn(
            "frame_rotation",
            &plan.frame_rot,
            quote!([[f64; 3]; 3]),
            &|o, k| matrix(o, &p.frame_rot[k].map(|r| r.to_vec())),
        ),
        frame_fn(
            "frame_angular_jacobian",
            &plan.frame_ang,
            quote!([[f64; #n]; 3]),
            &|o, k| matrix(o, &p.frame_ang_jac[k]),
        ),
    ]
}

/// The struct, its inherent constants and helpers, and its `GaitModel` implementation.
fn items(
    p: &Program,
    ty: &Ident,
    krate: &TokenStream,
    bodies: &Bodies,
    fused: bool,
) -> syn::Result<TokenStream> {
    let tree = &p.tree;
    let n = Literal::usize_unsuffixed(tree.dof());
    let name = &tree.name;
    let joint_names: Vec<&str> = tree.joints().map(|j| j.name.as_str()).collect();
    let frame_names: Vec<&str> = tree.frames.iter().map(|f| f.name.as_str()).collect();
    let consts = constants(&joint_names, &frame_names)?;
    let mass = literal(tree.moving_mass());
    let gravity = tree.gravity.map(literal);
    let tree_tokens = tree::tree_model(tree, krate);
    let bound = |x: f64| match x {
        f64::INFINITY => quote!(f64::INFINITY),
        f64::NEG_INFINITY => quote!(f64::NEG_INFINITY),
        x => literal(x),
    };
    let limits: Vec<_> = tree.joints().map(|j| j.limits).collect();
    let position_limits = limits.iter().map(|l| {
        let [lo, hi] = l.position.map(bound);
        quote!([#lo, #hi])
    });
    let effort_limits = limits.iter().map(|l| bound(l.effort));
    let velocity_limits = limits.iter().map(|l| bound(l.velocity));
    let doc_struct = format!(
        "The `{name}` model compiled by `gait_model!`: {n} joints ({}), {} bodies, {} frames, \
         moving mass {} kg.\n\nGeneralised coordinates are the movable joints in depth-first \
         order from the root link `{}`, the joints at each link in file order.",
        joint_names.join(", "),
        tree.bodies.len(),
        tree.frames.len(),
        tree.moving_mass(),
        tree.bodies[0].name,
    );
    let (inherent, methods) = trait_methods(krate, &n, bodies, fused);
    Ok(quote! {
        #[doc = #doc_struct]
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
        pub struct #ty;

        #[allow(
            clippy::approx_constant,
            clippy::excessive_precision,
            clippy::unreadable_literal,
            clippy::too_many_arguments
        )]
        impl #ty {
            #(#consts)*
            #(#inherent)*
        }

        #[allow(
            clippy::approx_constant,
            clippy::excessive_precision,
            clippy::unreadable_literal,
            clippy::too_many_arguments
        )]
        impl #krate::GaitModel<#n> for #ty {
            const NAME: &'static str = #name;
            const JOINT_NAMES: [&'static str; #n] = [#(#joint_names),*];
            const FRAME_NAMES: &'static [&'static str] = &[#(#frame_names),*];
            const TOTAL_MASS: f64 = #mass;
            const GRAVITY: [f64; 3] = [#(#gravity),*];
            const TREE: #krate::TreeModel = #tree_tokens;
            const POSITION_LIMITS: [[f64; 2]; #n] = [#(#position_limits),*];
            const EFFORT_LIMITS: [f64; #n] = [#(#effort_limits),*];
            const VELOCITY_LIMITS: [f64; #n] = [#(#velocity_limits),*];

            #(#methods)*
        }
    })
}
