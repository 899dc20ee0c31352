//! The model's items: what each method's bodies compute ([`Planned`], from the method table
//! [`METHODS`]), the bodies themselves ([`bodies`]), and the struct, its constants and its
//! `GaitModel` implementation around them ([`items`]).

use super::method::{self, Signature};
use super::methods::{Def, Takes, Value, METHODS};
use super::{
    array, constants, flatten, frame_match, jac_ids, jacobian_matrices, lane_ids, matrix, params,
    tree, Emitter, Outputs,
};
use crate::algo::{LaneJacobians, Program};
use crate::emit::fusion::Context;
use crate::emit::names::literal;
use crate::emit::parts::{Arith, Body, Outs};
use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};

/// Emits the model struct, its constants and its `GaitModel` implementation.
pub fn model(
    p: &Program,
    ty: &Ident,
    krate: &TokenStream,
    fused: bool,
) -> syn::Result<TokenStream> {
    let plan: Vec<Planned> = METHODS.iter().map(|d| Planned::new(d, p, fused)).collect();
    let (all_scalars, all_lanes) = fusion_outputs(&plan);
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
    let bodies: Vec<Bodies> = plan.into_iter().map(|m| bodies(&e, p, m, krate)).collect();
    items(p, ty, krate, &bodies, fused)
}

/// What one method's bodies compute: the scalar body (one per frame for a frame method), and
/// the fused body in lanes of a Jacobian that has one.
struct Planned<'p> {
    def: &'static Def,
    /// Per arm (one, or one per frame): what it returns and the nodes it computes.
    arms: Vec<(Value<'p>, Outputs)>,
    lanes: Option<Outputs>,
}

impl<'p> Planned<'p> {
    fn new(def: &'static Def, p: &'p Program, fused: bool) -> Planned<'p> {
        let arms = if def.per_frame() {
            p.tree.frames.len()
        } else {
            1
        };
        let arms: Vec<_> = (0..arms)
            .map(|k| {
                let value = (def.value)(p, k);
                let outputs = Outputs::scalar(match &value {
                    Value::Array(ids) => ids.clone(),
                    Value::Matrix(rows) => flatten(rows),
                    Value::Derivatives { value, jac, .. } => {
                        [value.to_vec(), jac_ids(jac)].concat()
                    }
                });
                (value, outputs)
            })
            .collect();
        // The fused (AVX2) code of a Jacobian along q, qd and qdd carries four derivatives to
        // a register: a quarter of the instructions, in three independent chains (one per input
        // family) that the CPU overlaps. Measured on biped4, `rnea_derivatives` 107 -> 93 ns and
        // `zmp_derivatives` 128 -> 99 ns. A single family (the mass matrix, frame Jacobians) is
        // one chain of dependent vector operations, slower than its scalar columns side by side
        // (`mass_matrix` 26 -> 45 ns), and so is the portable code on arrays of lanes
        // (`rnea_derivatives` 127 -> 151 ns): those stay scalar.
        // d tau / d qdd stays scalar there too, bit-identical to `mass_matrix` (3 ns more than
        // in lanes, measured).
        let lanes = match arms.first() {
            Some((
                Value::Derivatives {
                    value,
                    jac,
                    lanes: Some(lanes),
                    ..
                },
                _,
            )) if fused => {
                let scalar_dqdd = match lanes.dqdd {
                    Some(_) => Vec::new(),
                    None => flatten(&jac.dqdd),
                };
                Some(Outputs {
                    scalars: [value.to_vec(), scalar_dqdd].concat(),
                    lanes: lane_ids(lanes),
                })
            }
            _ => None,
        };
        Planned { def, arms, lanes }
    }
}

/// The outputs the fusion decisions are taken over, scalar and lane: the whole-model methods'
/// scalar bodies, then the lane bodies, then the frame methods' arms, each in the table's order
/// (every method: a product is fused only where no function reads it otherwise).
fn fusion_outputs(plan: &[Planned]) -> (Vec<crate::sym::Id>, Vec<crate::sym::LId>) {
    let over = || plan.iter();
    let whole = over()
        .filter(|m| !m.def.per_frame())
        .flat_map(|m| &m.arms[0].1.scalars);
    let lanes = over().flat_map(|m| &m.lanes);
    let frames = over()
        .filter(|m| m.def.per_frame())
        .flat_map(|m| m.arms.iter().flat_map(|(_, o)| &o.scalars));
    let scalars = whole
        .chain(lanes.clone().flat_map(|o| &o.scalars))
        .chain(frames)
        .copied()
        .collect();
    (scalars, lanes.flat_map(|o| &o.lanes).copied().collect())
}

/// One method's emitted bodies: the scalar one and the fused one in lanes, if any.
struct Bodies {
    def: &'static Def,
    scalar: Body,
    lanes: Option<Body>,
    /// How its Jacobians along q and qd were chosen (a sentence of its doc comment).
    choice: Option<String>,
}

/// The return value of `value` from the body's outputs `o` (and its lanes, for a lane body).
fn returned(
    value: &Value,
    o: &Outs,
    lanes: Option<&LaneJacobians>,
    dof: usize,
    krate: &TokenStream,
) -> TokenStream {
    match value {
        Value::Array(ids) => array(o, ids),
        Value::Matrix(rows) => matrix(o, rows),
        Value::Derivatives {
            ty,
            fields,
            value,
            jac,
            ..
        } => {
            let ty = format_ident!("{}", ty);
            let [f, fq, fqd, fqdd] = fields.map(|f| format_ident!("{}", f));
            let v = array(o, value);
            let [dq, dqd, dqdd] = jacobian_matrices(o, jac, lanes, dof);
            quote!(#krate::#ty { #f: #v, #fq: #dq, #fqd: #dqd, #fqdd: #dqdd })
        }
    }
}

/// The bodies of a planned method, emitted by `e`: a frame method's a `match` of its arms.
fn bodies(e: &Emitter, p: &Program, m: Planned, krate: &TokenStream) -> Bodies {
    let (def, dof) = (m.def, e.dof);
    if def.per_frame() {
        let n = Literal::usize_unsuffixed(dof);
        let panic_msg = format!(
            "frame index {{}} out of range: `{}` has {} frames",
            p.tree.name,
            p.tree.frames.len()
        );
        let arms = m
            .arms
            .iter()
            .enumerate()
            .map(|(k, (value, outs))| {
                let name = format!("{}_{k}", def.name);
                e.body(outs, &name, e.ariths, &|o| {
                    returned(value, o, None, dof, krate)
                })
            })
            .collect();
        let ret = (def.ret)(krate, &n);
        let scalar = frame_match(krate, def.name, arms, &ret, &n, &panic_msg, e.ariths);
        return Bodies {
            def,
            scalar,
            lanes: None,
            choice: None,
        };
    }
    let (value, outs) = &m.arms[0];
    let (lane_jac, choice) = match value {
        Value::Derivatives { lanes, jac, .. } => (*lanes, jac.analytical.map(|c| c.doc())),
        _ => (None, None),
    };
    let ret = |o: &Outs, lanes: Option<&LaneJacobians>| returned(value, o, lanes, dof, krate);
    let (scalar, lanes) = e.scalar_and_lanes(def.name, outs, m.lanes, lane_jac, &ret);
    Bodies {
        def,
        scalar,
        lanes,
        choice,
    }
}

/// The trait's methods (with their doc comments and counts) and the inherent items they call.
fn trait_methods(
    krate: &TokenStream,
    n: &Literal,
    bodies: &[Bodies],
    fused: bool,
) -> (Vec<TokenStream>, Vec<TokenStream>) {
    bodies
        .iter()
        .map(|b| {
            let q = if b.scalar.uses[0] {
                quote!(q)
            } else {
                quote!(_q)
            };
            let params = match b.def.takes {
                Takes::State => params(b.scalar.uses, n),
                Takes::Q => quote!(#q: &[f64; #n]),
                Takes::FrameQ => quote!(frame: usize, #q: &[f64; #n]),
            };
            let mut doc = format!("{}\n\n{}", b.def.summary, b.scalar.counts.doc());
            if let Some(choice) = &b.choice {
                doc += &format!("\n\n{choice}");
            }
            // The counts of the fused code, where it has its own body in lanes.
            if let Some(lanes) = &b.lanes {
                doc += &format!("\n\n{}", lanes.counts.lanes_doc());
            }
            let sig = Signature {
                krate,
                name: b.def.name,
                params,
                ret: (b.def.ret)(krate, n),
            };
            let (item, m) = method::method(&sig, &b.scalar, b.lanes.as_ref(), fused);
            (item, quote!(#[doc = #doc] #[inline] #m))
        })
        .unzip()
}

/// The struct, its inherent constants and helpers, and its `GaitModel` implementation.
fn items(
    p: &Program,
    ty: &Ident,
    krate: &TokenStream,
    bodies: &[Bodies],
    fused: bool,
) -> syn::Result<TokenStream> {
    let tree = &p.tree;
    let n = Literal::usize_unsuffixed(tree.dof());
    let name = &tree.name;
    let joint_names: Vec<&str> = tree.joints().map(|j| j.name.as_str()).collect();
    let frame_names: Vec<&str> = tree.frames.iter().map(|f| f.name.as_str()).collect();
    let mut consts = constants(&joint_names, &frame_names)?;
    consts.extend(p.graph.splines().iter().enumerate().map(|(i, s)| {
        let name = format_ident!("{}", crate::emit::lower::spline_name(i as u32));
        let value = tree::spline(s, krate);
        let doc = format!(
            "A spline joints follow their coordinates along ({} knots).",
            s.knots.len()
        );
        quote!(#[doc = #doc] #[allow(dead_code)] const #name: #krate::coupling::Spline = #value;)
    }));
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
    let defaults: Vec<f64> = tree.joints().map(|j| j.default).collect();
    let default_positions = defaults.iter().any(|&d| d != 0.0).then(|| {
        let values = defaults.iter().map(|&d| literal(d));
        quote!(const DEFAULT_POSITIONS: [f64; #n] = [#(#values),*];)
    });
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
    // `possible_missing_comma`: an angle difference in a `sin_cos` argument list
    // (`q[6] - (q[0] + q[1])`, a re-rooted chain's) carries the macro call's span in every token,
    // which clippy reads as an operator on a line of its own.
    Ok(quote! {
        #[doc = #doc_struct]
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
        pub struct #ty;

        #[allow(
            clippy::approx_constant,
            clippy::excessive_precision,
            clippy::unreadable_literal,
            clippy::too_many_arguments,
            clippy::possible_missing_comma
        )]
        impl #ty {
            #(#consts)*
            #(#inherent)*
        }

        #[allow(
            clippy::approx_constant,
            clippy::excessive_precision,
            clippy::unreadable_literal,
            clippy::too_many_arguments,
            clippy::possible_missing_comma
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
            #default_positions

            #(#methods)*
        }
    })
}
