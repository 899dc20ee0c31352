//! The depth-first walk that turns links and joints into bodies and frames, from any link.
//!
//! From the file's root link every joint is walked parent to child, as written. From another
//! link (the macro's `root = "..."` option, a stance foot) the joints on the path back to the
//! file's root are walked child to parent. Such a *reversed* joint keeps its coordinate's
//! meaning: the file says `X_parent_child(q) = O M(a, q)` (origin `O`, then a rotation about or
//! a slide along the axis `a`), so walked the other way it is
//! `X_child_parent(q) = M(a, q)^-1 O^-1 = M(-a, q) O^-1`: a joint at the child link's frame
//! moving about (along) `-a` by the same `q`, followed by the fixed offset `O^-1` to the parent
//! link's frame. The parent link becomes a body whose frame is that joint frame, with the link's
//! frame and inertia at `O^-1` in it. A coupled joint keeps its coupling `f` (the negated axis
//! carries the sign: `M(a, f(q))^-1 = M(-a, f(q))`), and the torque conjugate to `q` is the same
//! generalised force.

use super::{
    Body, Coupling, Frame, Inertia, Joint, JointKind, Limits, Pose, RawJointKind, RawModel, Tree,
};
use std::collections::HashMap;

/// The walk's inputs and the tree it builds.
pub(super) struct Lowering<'a> {
    pub raw: &'a RawModel,
    /// The validated limits of each raw joint.
    pub limits: &'a [Limits],
    pub link_index: &'a HashMap<&'a str, usize>,
    /// The joints at each link, as parent or as child, in file order.
    pub incident: &'a [Vec<usize>],
    pub visited: &'a mut [bool],
    pub tree: &'a mut Tree,
}

impl Lowering<'_> {
    /// Visits `link`, which lies at `pose` in `body`; `owns_body` when it is the body's own link.
    /// Its joints are taken in file order, each towards the link not yet visited.
    pub fn visit(&mut self, link: usize, body: usize, pose: Pose, owns_body: bool) {
        self.visited[link] = true;
        let raw = self.raw;
        if raw.links[link].frame {
            self.tree.frames.push(Frame {
                name: raw.links[link].name.clone(),
                body,
                offset: pose,
            });
        }
        if !owns_body {
            // A link merged through a fixed joint, or a reversed joint's parent link placed at
            // the joint's inverse origin: its inertia joins the body's.
            let merged = raw.links[link].inertia.transformed(&pose);
            let b = &mut self.tree.bodies[body];
            b.inertia = b.inertia.combined(&merged);
        }
        for &j in &self.incident[link] {
            let joint = &raw.joints[j];
            let reversed = joint.parent != raw.links[link].name;
            let next = if reversed {
                &joint.parent
            } else {
                &joint.child
            };
            let next = self.link_index[next.as_str()];
            if self.visited[next] {
                continue;
            }
            // The joint frame in the body, and the next link's pose in the joint frame.
            let (origin, beyond) = if reversed {
                (pose, joint.origin.inverse())
            } else {
                (pose.then(&joint.origin), Pose::IDENTITY)
            };
            let kind = match joint.kind {
                RawJointKind::Fixed => {
                    self.visit(next, body, origin.then(&beyond), false);
                    continue;
                }
                RawJointKind::Revolute => JointKind::Revolute,
                RawJointKind::Prismatic => JointKind::Prismatic,
            };
            let n = joint.axis.iter().map(|x| x * x).sum::<f64>().sqrt();
            let sign = if reversed { -1.0 } else { 1.0 };
            self.tree.bodies.push(Body {
                name: raw.links[next].name.clone(),
                parent: Some(body),
                joint: Some(Joint {
                    name: joint.name.clone(),
                    kind,
                    origin,
                    axis: joint.axis.map(|x| super::geometry::clean(sign * x / n)),
                    coordinate: 0,
                    coupling: Coupling::IDENTITY,
                    mimic: false,
                    limits: self.limits[j],
                    default: joint.default,
                }),
                inertia: if reversed {
                    Inertia::ZERO
                } else {
                    raw.links[next].inertia
                },
            });
            let new_body = self.tree.bodies.len() - 1;
            self.visit(next, new_body, beyond, !reversed);
        }
    }
}
