//! The validated tree as static data (`TREE`), which the interpreted oracle runs on.

use super::names::literal;
use crate::ir::{Coupling, JointKind, Pose, Spline, Tree};
use proc_macro2::{Literal, TokenStream};
use quote::quote;

pub fn tree_model(tree: &Tree, krate: &TokenStream) -> TokenStream {
    let m3 = |m: &[[f64; 3]; 3]| {
        let rows = m.iter().map(|r| {
            let r = r.map(literal);
            quote!([#(#r),*])
        });
        quote!([#(#rows),*])
    };
    let v3 = |v: &[f64; 3]| {
        let v = v.map(literal);
        quote!([#(#v),*])
    };
    let pose = |p: &Pose| {
        let (r, t) = (m3(&p.rot), v3(&p.pos));
        quote!(#krate::tree::Pose { rot: #r, pos: #t })
    };
    let bodies = tree.bodies.iter().map(|b| {
        let name = &b.name;
        let parent = match b.parent {
            Some(p) => {
                let p = Literal::usize_unsuffixed(p);
                quote!(Some(#p))
            }
            None => quote!(None),
        };
        let joint = match &b.joint {
            Some(j) => {
                let jname = &j.name;
                let kind = match j.kind {
                    JointKind::Revolute => quote!(#krate::tree::JointKind::Revolute),
                    JointKind::Prismatic => quote!(#krate::tree::JointKind::Prismatic),
                };
                let origin = pose(&j.origin);
                let axis = v3(&j.axis);
                let coordinate = Literal::usize_unsuffixed(j.coordinate);
                let coupling = coupling(&j.coupling, krate);
                let mimic = j.mimic;
                quote!(Some(#krate::tree::JointModel {
                    name: #jname, kind: #kind, origin: #origin, axis: #axis,
                    coordinate: #coordinate, coupling: #coupling, mimic: #mimic,
                }))
            }
            None => quote!(None),
        };
        let mass = literal(b.inertia.mass);
        let com = v3(&b.inertia.com);
        let inertia = m3(&b.inertia.inertia);
        quote!(#krate::tree::BodyModel { name: #name, parent: #parent, joint: #joint, mass: #mass, com: #com, inertia: #inertia })
    });
    let frames = tree.frames.iter().map(|f| {
        let name = &f.name;
        let body = Literal::usize_unsuffixed(f.body);
        let offset = pose(&f.offset);
        quote!(#krate::tree::FrameModel { name: #name, body: #body, offset: #offset })
    });
    let name = &tree.name;
    let gravity = v3(&tree.gravity);
    quote!(#krate::TreeModel {
        name: #name,
        bodies: &[#(#bodies),*],
        frames: &[#(#frames),*],
        gravity: #gravity,
    })
}

/// A coupling as `gaitgen::coupling::Coupling`.
fn coupling(c: &Coupling, krate: &TokenStream) -> TokenStream {
    match c {
        Coupling::Linear { multiplier, offset } => {
            let (m, o) = (literal(*multiplier), literal(*offset));
            quote!(#krate::coupling::Coupling::Linear { multiplier: #m, offset: #o })
        }
        Coupling::Polynomial(coefficients) => {
            let c = coefficients.iter().map(|&x| literal(x));
            quote!(#krate::coupling::Coupling::Polynomial(&[#(#c),*]))
        }
        Coupling::Spline(s) => {
            let s = spline(s, krate);
            quote!(#krate::coupling::Coupling::Spline(&#s))
        }
    }
}

/// A spline as `gaitgen::coupling::Spline`.
pub fn spline(s: &Spline, krate: &TokenStream) -> TokenStream {
    let knots = s.knots.iter().map(|&x| literal(x));
    let coefficients = s.coefficients.iter().map(|c| {
        let c = c.map(literal);
        quote!([#(#c),*])
    });
    quote!(#krate::coupling::Spline { knots: &[#(#knots),*], coefficients: &[#(#coefficients),*] })
}
