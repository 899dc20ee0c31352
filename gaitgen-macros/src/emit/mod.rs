//! Stage 5: emission. Lowers the graph to straight-line Rust and wraps it in the model's items.
//!
//! One module per step:
//! - [`fusion`]: which products become multiply-adds, decided once for the whole model;
//! - [`lower`]: the nodes a function reaches, in topological order, into `let` statements;
//! - [`parts`]: a statement list as one block, or cut by liveness into functions;
//! - [`methods`]: the table of generated methods, each declared once;
//! - [`method`]: a method of the trait and its portable and fused instantiations;
//! - [`model`](mod@model): each method's bodies planned from the table and emitted, and the model's items;
//! - [`tree`] (the static `TREE`), [`names`], [`counts`].
//!
//! Nothing else is emitted: no loops, no branches on model data, no allocation.

mod counts;
mod fusion;
mod lower;
mod method;
mod methods;
mod model;
mod names;
mod parts;
mod tree;

pub use model::model;
pub use names::{const_name, type_name};

use crate::algo::{Jacobians, LaneJacobians};
use crate::sym::{Graph, Id, LId, LaneGraph};
use counts::Counts;
use fusion::Context;
use parts::{Arith, Body, Emitted, Outs, PartSpec};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};
use rustc_hash::FxHashMap as HashMap;

fn array(o: &Outs, ids: &[Id]) -> TokenStream {
    names::tokens(&array_text(o, ids))
}

fn matrix(o: &Outs, rows: &[Vec<Id>]) -> TokenStream {
    let rows: Vec<String> = rows.iter().map(|r| array_text(o, r)).collect();
    names::tokens(&format!("[{}]", rows.join(", ")))
}

/// `[a, b, ...]` of the outputs `ids`, as text.
fn array_text(o: &Outs, ids: &[Id]) -> String {
    let items: Vec<&str> = ids.iter().map(|&id| o.s(id)).collect();
    format!("[{}]", items.join(", "))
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
        let rows: Vec<&str> = rows.iter().map(|r| o.l(r[0])).collect();
        return names::tokens(&format!("[{}]", rows.join(", ")));
    }
    let name = |i: usize, k: usize| format!("{prefix}{i}_{k}");
    let mut text = String::from("{\n");
    for (i, r) in rows.iter().enumerate() {
        for (k, &v) in r.iter().enumerate() {
            text += &format!("let {} = {};\n", name(i, k), o.l(v));
        }
    }
    let out: Vec<String> = (0..rows.len())
        .map(|i| {
            let row: Vec<String> = (0..n)
                .map(|j| format!("{}[{}]", name(i, j / 4), j % 4))
                .collect();
            format!("[{}]", row.join(", "))
        })
        .collect();
    text += &format!("[{}]\n}}", out.join(", "));
    names::tokens(&text)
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
    /// The bodies of a method: the scalar one (portable, and fused too when there is no lane
    /// body) and the lane one of a Jacobian (fused), with `ret` building the value from either.
    fn scalar_and_lanes(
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
    let mut seen = HashMap::default();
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
