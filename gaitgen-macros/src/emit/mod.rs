//! Stage 5: emission. Lowers the graph to straight-line Rust and wraps it in the model's items.
//!
//! One module per step:
//! - [`fusion`]: which products become multiply-adds, decided once for the whole model;
//! - [`lower`]: the nodes a function reaches, in topological order, into `let` statements;
//! - [`parts`]: a statement list as one block, or cut by liveness into functions;
//! - [`method`]: a method of the trait and its portable and fused instantiations;
//! - [`tree`] (the static `TREE`), [`names`], [`counts`].
//!
//! Nothing else is emitted: no loops, no branches on model data, no allocation.

mod counts;
mod fusion;
mod lower;
mod method;
mod names;
mod parts;
mod tree;

pub use names::{const_name, type_name};

use crate::algo::{Jacobians, LaneJacobians, Program};
use crate::sym::{Graph, Id, LId, LaneGraph};
use counts::Counts;
use fusion::Context;
use method::Signature;
use names::literal;
use parts::{Arith, Body, Emitted, Outs, PartSpec};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};
use std::collections::HashMap;

fn array(o: &Outs, ids: &[Id]) -> TokenStream {
    let items = ids.iter().map(|&id| o.s(id));
    quote!([#(#items),*])
}

fn matrix(o: &Outs, rows: &[Vec<Id>]) -> TokenStream {
    let rows = rows.iter().map(|r| array(o, r));
    quote!([#(#rows),*])
}

fn flatten<T: Copy>(rows: &[Vec<T>]) -> Vec<T> {
    rows.iter().flatten().copied().collect()
}

fn jac_ids(j: &Jacobians) -> Vec<Id> {
    [flatten(&j.dq), flatten(&j.dqd), flatten(&j.dqdd)].concat()
}

fn lane_ids(j: &LaneJacobians) -> Vec<LId> {
    let dqdd = j.dqdd.as_deref().map(flatten).unwrap_or_default();
    [flatten(&j.dq), flatten(&j.dqd), dqdd].concat()
}

/// The three Jacobian matrices a body computed: from lanes where it has them (a lane body
/// without `dqdd` lanes computes d / d qdd in scalars), else from the scalar nodes.
fn jacobian_matrices(
    o: &Outs,
    scalar: &Jacobians,
    lanes: Option<&LaneJacobians>,
    dof: usize,
) -> [TokenStream; 3] {
    match lanes {
        None => [
            matrix(o, &scalar.dq),
            matrix(o, &scalar.dqd),
            matrix(o, &scalar.dqdd),
        ],
        Some(j) => [
            lane_matrix(o, &j.dq, dof, "dq"),
            lane_matrix(o, &j.dqd, dof, "dqd"),
            match &j.dqdd {
                Some(dqdd) => lane_matrix(o, dqdd, dof, "dqdd"),
                None => matrix(o, &scalar.dqdd),
            },
        ],
    }
}

/// A Jacobian `[[f64; n]; rows]` from its lane rows (`[row][chunk]`): the rows themselves for
/// four joints, else a block that unpacks the chunks.
fn lane_matrix(o: &Outs, rows: &[Vec<LId>], n: usize, prefix: &str) -> TokenStream {
    if n == 4 {
        let rows = rows.iter().map(|r| o.l(r[0]));
        return quote!([#(#rows),*]);
    }
    let name = |i: usize, k: usize| format_ident!("{}{}_{}", prefix, i, k);
    let mut stmts = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        for (k, &v) in r.iter().enumerate() {
            let (name, v) = (name(i, k), o.l(v));
            stmts.push(quote!(let #name = #v;));
        }
    }
    let out = (0..rows.len()).map(|i| {
        let row = (0..n).map(|j| {
            let (name, lane) = (name(i, j / 4), Literal::usize_unsuffixed(j % 4));
            quote!(#name[#lane])
        });
        quote!([#(#row),*])
    });
    quote!({ #(#stmts)* [#(#out),*] })
}

/// What a function body computes: scalar outputs, and lane outputs (Jacobian rows).
struct Outputs {
    scalars: Vec<Id>,
    lanes: Vec<LId>,
}

impl Outputs {
    fn scalar(ids: Vec<Id>) -> Outputs {
        Outputs {
            scalars: ids,
            lanes: Vec::new(),
        }
    }
}

/// What every body of one model is emitted with.
struct Emitter<'a> {
    g: &'a Graph,
    lg: &'a LaneGraph,
    ctx: Context,
    dof: usize,
    /// The arithmetics the scalar bodies are instantiated in.
    ariths: &'a [Arith],
}

impl Emitter<'_> {
    /// Lowers and emits the body computing `outs`; `name` names its parts, `ariths` the
    /// arithmetics they are instantiated in.
    fn body(
        &self,
        outs: &Outputs,
        name: &str,
        ariths: &[Arith],
        ret: &dyn Fn(&Outs) -> TokenStream,
    ) -> Body {
        let l = lower::lower(self.g, self.lg, &outs.scalars, &outs.lanes, &self.ctx);
        let spec = PartSpec {
            krate: &self.ctx.krate,
            name,
            dof: self.dof,
            ariths,
        };
        parts::emit(l, &outs.scalars, &outs.lanes, &spec, ret)
    }
}

impl Emitter<'_> {
    /// The bodies of a Jacobian function: the scalar one (portable, and fused too when there is
    /// no lane body) and the lane one (fused), with `ret` building the value from either.
    fn jacobian(
        &self,
        name: &str,
        scalar: &Outputs,
        lanes: Option<Outputs>,
        lane_jac: Option<&LaneJacobians>,
        ret: &dyn Fn(&Outs, Option<&LaneJacobians>) -> TokenStream,
    ) -> (Body, Option<Body>) {
        let ariths = if lanes.is_some() {
            &self.ariths[..1]
        } else {
            self.ariths
        };
        let scalar = self.body(scalar, name, ariths, &|o| ret(o, None));
        let lanes = lanes.map(|b| {
            let lanes_name = format!("{name}_lanes");
            self.body(&b, &lanes_name, &[Arith::Fused], &|o| ret(o, lane_jac))
        });
        (scalar, lanes)
    }
}

fn params(uses: [bool; 3], n: &Literal) -> TokenStream {
    let names = ["q", "qd", "qdd"];
    let ps = (0..3).map(|k| {
        let name = if uses[k] {
            format_ident!("{}", names[k])
        } else {
            format_ident!("_{}", names[k])
        };
        quote!(#name: &[f64; #n])
    });
    quote!(#(#ps),*)
}

/// The body of a frame method, `match frame { k => ..., _ => panic!(..) }`, from the body of
/// each frame. Small arms all in one generic block; when some arm is parted, each arm is an
/// item of its own and the match is written per arithmetic.
fn frame_match(
    krate: &TokenStream,
    name: &str,
    arms: Vec<Body>,
    ret: &TokenStream,
    n: &Literal,
    panic_msg: &str,
    ariths: &[Arith],
) -> Body {
    let uses = [arms.iter().any(|a| a.uses[0]), false, false];
    let counts = arms.iter().fold(Counts::default(), |c, a| c.max(a.counts));
    let blocks: Option<Vec<&TokenStream>> = arms
        .iter()
        .map(|a| match &a.code {
            Emitted::Block(b) => Some(b),
            Emitted::Parts { .. } => None,
        })
        .collect();
    let arm = |k: usize, body: TokenStream| {
        let k = Literal::usize_unsuffixed(k);
        quote!(#k => #body)
    };
    let code = match blocks {
        Some(blocks) => {
            let arms = blocks
                .into_iter()
                .enumerate()
                .map(|(k, b)| arm(k, b.clone()));
            Emitted::Block(quote!({
                match frame {
                    #(#arms,)*
                    _ => panic!(#panic_msg, frame),
                }
            }))
        }
        None => {
            let mut items = Vec::new();
            let mut calls: Vec<HashMap<Arith, TokenStream>> = Vec::new();
            for (k, a) in arms.iter().enumerate() {
                match &a.code {
                    Emitted::Block(block) => {
                        let ident = format_ident!("{}_{}_with", name, k);
                        let q = if a.uses[0] { quote!(q) } else { quote!(_q) };
                        items.push(quote! {
                            #[inline(always)]
                            fn #ident<A: #krate::arith::Arith>(#q: &[f64; #n]) -> #ret #block
                        });
                        calls.push(
                            ariths
                                .iter()
                                .map(|&x| {
                                    let path = x.path(krate);
                                    (x, quote!(Self::#ident::<#path>(q)))
                                })
                                .collect(),
                        );
                    }
                    Emitted::Parts {
                        items: i, drivers, ..
                    } => {
                        items.push(i.clone());
                        calls.push(drivers.clone());
                    }
                }
            }
            let drivers = ariths
                .iter()
                .map(|&x| {
                    let arms = calls.iter().enumerate().map(|(k, c)| arm(k, c[&x].clone()));
                    let body = quote!({
                        match frame {
                            #(#arms,)*
                            _ => panic!(#panic_msg, frame),
                        }
                    });
                    (x, body)
                })
                .collect();
            Emitted::Parts {
                items: quote!(#(#items)*),
                drivers,
            }
        }
    };
    Body { counts, uses, code }
}

/// The model's joint and frame index constants; two names mapping to one constant are an
/// error.
fn constants(joint_names: &[&str], frame_names: &[&str]) -> syn::Result<Vec<TokenStream>> {
    let mut seen = HashMap::new();
    let mut consts = Vec::new();
    for (kind, names) in [("JOINT", joint_names), ("FRAME", frame_names)] {
        for (i, nm) in names.iter().enumerate() {
            let c = format!("{kind}_{}", const_name(nm));
            if let Some(prev) = seen.insert(c.clone(), *nm) {
                return Err(syn::Error::new(
                    Span::call_site(),
                    format!(
                        "{} names `{prev}` and `{nm}` both map to the constant `{c}`: rename one",
                        kind.to_lowercase()
                    ),
                ));
            }
            let ident = Ident::new(&c, Span::call_site());
            let doc = if kind == "JOINT" {
                format!("Index of joint `{nm}` in `q`, `qd`, `qdd` and `tau`.")
            } else {
                format!("Index of frame `{nm}` for `frame_position` and the other frame methods.")
            };
            let i = Literal::usize_unsuffixed(i);
            consts.push(quote!(#[doc = #doc] pub const #ident: usize = #i;));
        }
    }
    Ok(consts)
}

/// Every body of the model's trait methods.
struct Bodies {
    rnea: Body,
    rnea_d: Body,
    rnea_d_lanes: Option<Body>,
    mass: Body,
    frame_pos: Body,
    frame_jac: Body,
    frame_rot: Body,
    frame_ang: Body,
    com: Body,
    gcom: Body,
    zmp: Body,
    zmp_d: Body,
    zmp_d_lanes: Option<Body>,
    force: Body,
    force_d: Body,
}

/// The trait's methods (with their doc comments and counts) and the inherent items they call.
fn trait_methods(
    krate: &TokenStream,
    n: &Literal,
    b: &Bodies,
    fused: bool,
) -> (Vec<TokenStream>, Vec<TokenStream>) {
    let doc = |what: &str, c: Counts| format!("{what}\n\n{}", c.doc());
    // The counts of the fused code, where it has its own body in lanes.
    let lanes_doc = |f: &Option<Body>| match f {
        Some(f) => format!("\n\n{}", f.counts.lanes_doc()),
        None => String::new(),
    };
    let q_of = |uses: bool| if uses { quote!(q) } else { quote!(_q) };
    let q_only = |b: &Body| {
        let q = q_of(b.uses[0]);
        quote!(#q: &[f64; #n])
    };
    let q_frame = |b: &Body| {
        let q = q_of(b.uses[0]);
        quote!(frame: usize, #q: &[f64; #n])
    };
    let methods: Vec<MethodRow> = vec![
        (
            doc(
                "Inverse dynamics: the unrolled Newton-Euler recursions (eqs 5-7).",
                b.rnea.counts,
            ),
            "rnea",
            params(b.rnea.uses, n),
            quote!([f64; #n]),
            &b.rnea,
            None,
        ),
        (
            doc(
                "Torques and their exact Jacobians w.r.t. q, qd, qdd.",
                b.rnea_d.counts,
            ) + &lanes_doc(&b.rnea_d_lanes),
            "rnea_derivatives",
            params(b.rnea_d.uses, n),
            quote!(#krate::RneaDerivatives<#n>),
            &b.rnea_d,
            b.rnea_d_lanes.as_ref(),
        ),
        (
            doc(
                "Joint-space mass matrix M(q) = d tau / d qdd.",
                b.mass.counts,
            ),
            "mass_matrix",
            q_only(&b.mass),
            quote!([[f64; #n]; #n]),
            &b.mass,
            None,
        ),
        (
            doc(
                "World position of a frame (largest arm's count below).",
                b.frame_pos.counts,
            ),
            "frame_position",
            q_frame(&b.frame_pos),
            quote!([f64; 3]),
            &b.frame_pos,
            None,
        ),
        (
            doc(
                "Jacobian d position / d q of a frame (largest arm's count below).",
                b.frame_jac.counts,
            ),
            "frame_jacobian",
            q_frame(&b.frame_jac),
            quote!([[f64; #n]; 3]),
            &b.frame_jac,
            None,
        ),
        (
            doc(
                "Rotation `root_R_frame` of a frame (largest arm's count below).",
                b.frame_rot.counts,
            ),
            "frame_rotation",
            q_frame(&b.frame_rot),
            quote!([[f64; 3]; 3]),
            &b.frame_rot,
            None,
        ),
        (
            doc(
                "Angular Jacobian of a frame, `omega = J qd` in root axes (largest arm's count \
                 below).",
                b.frame_ang.counts,
            ),
            "frame_angular_jacobian",
            q_frame(&b.frame_ang),
            quote!([[f64; #n]; 3]),
            &b.frame_ang,
            None,
        ),
        (
            doc(
                "Centre of mass of the moving bodies, root frame.",
                b.com.counts,
            ),
            "com",
            q_only(&b.com),
            quote!([f64; 3]),
            &b.com,
            None,
        ),
        (
            doc(
                "Ground projection of the centre of mass (eq 11).",
                b.gcom.counts,
            ),
            "gcom",
            q_only(&b.gcom),
            quote!([f64; 3]),
            &b.gcom,
            None,
        ),
        (
            doc(
                "Zero-moment point on the ground plane (eq 10 with rotational inertia).",
                b.zmp.counts,
            ),
            "zmp",
            params(b.zmp.uses, n),
            quote!([f64; 3]),
            &b.zmp,
            None,
        ),
        (
            doc(
                "ZMP and its exact Jacobians w.r.t. q, qd, qdd.",
                b.zmp_d.counts,
            ) + &lanes_doc(&b.zmp_d_lanes),
            "zmp_derivatives",
            params(b.zmp_d.uses, n),
            quote!(#krate::ZmpDerivatives<#n>),
            &b.zmp_d,
            b.zmp_d_lanes.as_ref(),
        ),
        (
            doc(
                "Support force: what the stance foot transmits to the moving bodies, root frame.",
                b.force.counts,
            ),
            "support_force",
            params(b.force.uses, n),
            quote!([f64; 3]),
            &b.force,
            None,
        ),
        (
            doc(
                "Support force and its exact Jacobians w.r.t. q, qd, qdd.",
                b.force_d.counts,
            ),
            "support_force_derivatives",
            params(b.force_d.uses, n),
            quote!(#krate::ForceDerivatives<#n>),
            &b.force_d,
            None,
        ),
    ];
    methods
        .into_iter()
        .map(|(doc, name, params, ret, scalar, lanes)| {
            let sig = Signature {
                krate,
                name,
                params,
                ret,
            };
            let (item, m) = method::method(&sig, scalar, lanes, fused);
            (item, quote!(#[doc = #doc] #[inline] #m))
        })
        .unzip()
}

/// A method to emit: doc comment, name, parameters, return type, its scalar body and its lane
/// body (the fused code of a Jacobian, if it has one).
type MethodRow<'a> = (
    String,
    &'a str,
    TokenStream,
    TokenStream,
    &'a Body,
    Option<&'a Body>,
);

/// Emits the model struct, its constants and its `GaitModel` implementation.
pub fn model(
    p: &Program,
    ty: &Ident,
    krate: &TokenStream,
    fused: bool,
) -> syn::Result<TokenStream> {
    let g = &p.graph;
    let tree = &p.tree;
    let dof = tree.dof();
    let n = Literal::usize_unsuffixed(dof);
    let lg = &p.lanes;
    let jac_body =
        |values: &[Id], jac: &Jacobians| Outputs::scalar([values.to_vec(), jac_ids(jac)].concat());
    let rnea_b = Outputs::scalar(p.tau.clone());
    let rnea_d_b = jac_body(&p.tau, &p.tau_jac);
    let mass_b = Outputs::scalar(flatten(&p.tau_jac.dqdd));
    let com_b = Outputs::scalar(p.com.to_vec());
    let gcom_b = Outputs::scalar(p.gcom.to_vec());
    let zmp_b = Outputs::scalar(p.zmp.to_vec());
    let zmp_d_b = jac_body(&p.zmp, &p.zmp_jac);
    let force_b = Outputs::scalar(p.support_force.to_vec());
    let force_d_b = jac_body(&p.support_force, &p.support_force_jac);
    // The fused (AVX2) code of a Jacobian along q, qd and qdd carries four derivatives to a
    // register: a quarter of the instructions, in three independent chains (one per input
    // family) that the CPU overlaps. Measured on biped4, `rnea_derivatives` 107 -> 93 ns and
    // `zmp_derivatives` 128 -> 99 ns. A single family (the mass matrix, frame Jacobians) is
    // one chain of dependent vector operations, slower than its scalar columns side by side
    // (`mass_matrix` 26 -> 45 ns), and so is the portable code on arrays of lanes
    // (`rnea_derivatives` 127 -> 151 ns): those stay scalar.
    // d tau / d qdd stays scalar there too, bit-identical to `mass_matrix` (3 ns more than in
    // lanes, measured).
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
    let rnea_d_lb = lanes_body(&p.tau, &p.tau_jac, &p.tau_lanes);
    let zmp_d_lb = lanes_body(&p.zmp, &p.zmp_jac, &p.zmp_lanes);
    let frame_pos_b: Vec<Outputs> = p
        .frame_pos
        .iter()
        .map(|f| Outputs::scalar(f.to_vec()))
        .collect();
    let frame_jac_b: Vec<Outputs> = p
        .frame_jac
        .iter()
        .map(|j| Outputs::scalar(flatten(j)))
        .collect();
    let frame_rot_b: Vec<Outputs> = p
        .frame_rot
        .iter()
        .map(|r| Outputs::scalar(r.iter().flatten().copied().collect()))
        .collect();
    let frame_ang_b: Vec<Outputs> = p
        .frame_ang_jac
        .iter()
        .map(|j| Outputs::scalar(flatten(j)))
        .collect();
    let all = [
        &rnea_b, &rnea_d_b, &mass_b, &com_b, &gcom_b, &zmp_b, &zmp_d_b,
    ]
    .into_iter()
    .chain(rnea_d_lb.iter().chain(&zmp_d_lb))
    .chain(&frame_pos_b)
    .chain(&frame_jac_b)
    .chain(&frame_rot_b)
    .chain(&frame_ang_b);
    let (mut all_scalars, mut all_lanes) = (Vec::new(), Vec::new());
    for b in all {
        all_scalars.extend(&b.scalars);
        all_lanes.extend(&b.lanes);
    }
    let ariths: &[Arith] = if fused {
        &[Arith::Portable, Arith::Fused]
    } else {
        &[Arith::Portable]
    };
    let e = Emitter {
        g,
        lg,
        ctx: Context::new(g, lg, &all_scalars, &all_lanes, krate),
        dof,
        ariths,
    };
    let rnea = e.body(&rnea_b, "rnea", e.ariths, &|o| array(o, &p.tau));
    let rnea_d_ret = |o: &Outs, lanes: Option<&LaneJacobians>| {
        let tau = array(o, &p.tau);
        let [dq, dqd, dqdd] = jacobian_matrices(o, &p.tau_jac, lanes, dof);
        quote!(#krate::RneaDerivatives { tau: #tau, dtau_dq: #dq, dtau_dqd: #dqd, dtau_dqdd: #dqdd })
    };
    let (rnea_d, rnea_d_lanes) = e.jacobian(
        "rnea_derivatives",
        &rnea_d_b,
        rnea_d_lb,
        p.tau_lanes.as_ref(),
        &rnea_d_ret,
    );
    let mass_fn = e.body(&mass_b, "mass_matrix", ariths, &|o| {
        matrix(o, &p.tau_jac.dqdd)
    });
    let com = e.body(&com_b, "com", ariths, &|o| array(o, &p.com));
    let gcom = e.body(&gcom_b, "gcom", ariths, &|o| array(o, &p.gcom));
    let zmp = e.body(&zmp_b, "zmp", ariths, &|o| array(o, &p.zmp));
    let zmp_d_ret = |o: &Outs, lanes: Option<&LaneJacobians>| {
        let z = array(o, &p.zmp);
        let [dq, dqd, dqdd] = jacobian_matrices(o, &p.zmp_jac, lanes, dof);
        quote!(#krate::ZmpDerivatives { zmp: #z, dzmp_dq: #dq, dzmp_dqd: #dqd, dzmp_dqdd: #dqdd })
    };
    let (zmp_d, zmp_d_lanes) = e.jacobian(
        "zmp_derivatives",
        &zmp_d_b,
        zmp_d_lb,
        p.zmp_lanes.as_ref(),
        &zmp_d_ret,
    );
    let force = e.body(&force_b, "support_force", ariths, &|o| {
        array(o, &p.support_force)
    });
    let force_d = e.body(&force_d_b, "support_force_derivatives", ariths, &|o| {
        let f = array(o, &p.support_force);
        let [dq, dqd, dqdd] = jacobian_matrices(o, &p.support_force_jac, None, dof);
        quote!(#krate::ForceDerivatives { force: #f, dforce_dq: #dq, dforce_dqd: #dqd, dforce_dqdd: #dqdd })
    });

    // Frames: one straight-line arm per frame.
    let n_frames = tree.frames.len();
    let name = &tree.name;
    let panic_msg = format!("frame index {{}} out of range: `{name}` has {n_frames} frames");
    let frame_fn = |fname: &str,
                    outs: &[Outputs],
                    ret_ty: TokenStream,
                    ret: &dyn Fn(&Outs, usize) -> TokenStream| {
        let arms = outs
            .iter()
            .enumerate()
            .map(|(k, b)| e.body(b, &format!("{fname}_{k}"), ariths, &|o| ret(o, k)))
            .collect();
        frame_match(krate, fname, arms, &ret_ty, &n, &panic_msg, ariths)
    };
    let frame_pos = frame_fn("frame_position", &frame_pos_b, quote!([f64; 3]), &|o, k| {
        array(o, &p.frame_pos[k])
    });
    let frame_jac = frame_fn(
        "frame_jacobian",
        &frame_jac_b,
        quote!([[f64; #n]; 3]),
        &|o, k| matrix(o, &p.frame_jac[k]),
    );
    let frame_rot = frame_fn(
        "frame_rotation",
        &frame_rot_b,
        quote!([[f64; 3]; 3]),
        &|o, k| matrix(o, &p.frame_rot[k].map(|r| r.to_vec())),
    );
    let frame_ang = frame_fn(
        "frame_angular_jacobian",
        &frame_ang_b,
        quote!([[f64; #n]; 3]),
        &|o, k| matrix(o, &p.frame_ang_jac[k]),
    );

    // Names and constants.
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
        n_frames,
        tree.moving_mass(),
        tree.bodies[0].name,
    );
    let bodies = Bodies {
        rnea,
        rnea_d,
        rnea_d_lanes,
        mass: mass_fn,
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
    };
    let (inherent, methods) = trait_methods(krate, &n, &bodies, fused);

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
