//! Bodies: a lowered statement list emitted as one block, or cut into functions.
//!
//! A body of at most [`PART`] statements is one block of `let` bindings, which LLVM keeps in
//! registers. A larger one is cut into parts of at most [`PART`] statements: rustc's and LLVM's
//! time grow faster than linearly with the size of one function, and each `let` opens a lexical
//! scope nested in the previous one, which LLVM's debug-info writer walks recursively: with
//! debug info (the dev and test profiles) rustc 1.95 crashes at 3000 of them in one function.
//! Each part is a function of its own, so inside it every intermediate is still a `let`, a
//! register or LLVM's own spill slot.
//!
//! Values cross parts through a small scratch array: a value read by a later part is stored
//! once, right after it is computed, and loaded once by each part that reads it. Two choices
//! keep that traffic small:
//! - **cut points by liveness**: each cut is placed, within a window, where the fewest values
//!   are live (computed before it and read after it);
//! - **slots by linear scan**: the array has a slot per value only while it is live, freed for
//!   later values after the last part that reads it, so it stays a few kilobytes.
//!
//! Outputs are stored into an output array where they are computed. The parts are generic over
//! the arithmetic; each is instantiated in non-inlined wrappers, the fused one compiled for AVX2
//! and FMA, so that every part runs in the same arithmetic as a small body.

use super::counts::Counts;
use super::lower::{Instr, Lowered, Val};
use super::names::tokens;
use crate::sym::{Id, LId};
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use rustc_hash::FxHashMap as HashMap;
use std::fmt::Write;

/// The most statements in one block: bodies above it are cut into parts of at most this many.
pub const PART: usize = 1500;

/// The shortest part the cut search considers, so that a cut at a quiet point does not make
/// many tiny functions.
const MIN_PART: usize = PART / 2;

/// An arithmetic a body is instantiated in (`gaitgen::arith::Portable` or `Fused`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Arith {
    /// Plain IEEE operations.
    Portable,
    /// Fused multiply-adds and AVX2 lanes, in code compiled for AVX2 and FMA.
    Fused,
}

impl Arith {
    /// Its type's path.
    pub fn path(self, krate: &TokenStream) -> TokenStream {
        match self {
            Arith::Portable => quote!(#krate::arith::Portable),
            Arith::Fused => quote!(#krate::arith::Fused),
        }
    }

    fn suffix(self) -> &'static str {
        match self {
            Arith::Portable => "portable",
            Arith::Fused => "fused",
        }
    }
}

/// How a body's return value reads its outputs, as text.
pub struct Outs {
    scalars: HashMap<Id, String>,
    lanes: HashMap<LId, String>,
}

impl Outs {
    /// A scalar output.
    pub fn s(&self, id: Id) -> &str {
        &self.scalars[&id]
    }

    /// A lane output, as `[f64; 4]`.
    pub fn l(&self, id: LId) -> &str {
        &self.lanes[&id]
    }
}

/// A body emitted: either one block in the generic arithmetic `A`, or parts with a driver per
/// arithmetic.
pub enum Emitted {
    /// The block `{ stmts; value }`, to be placed in a function generic over `A: Arith`.
    Block(TokenStream),
    /// Parts: the inherent items (generic parts and their wrappers), and the driver block of
    /// each arithmetic, which calls them in turn and builds the value.
    Parts {
        items: TokenStream,
        drivers: HashMap<Arith, TokenStream>,
    },
}

/// A body ready to be placed in a method.
pub struct Body {
    /// Its operation counts.
    pub counts: Counts,
    /// Whether q, qd, qdd are read.
    pub uses: [bool; 3],
    /// Its code.
    pub code: Emitted,
}

/// What a parted body is built for.
pub struct PartSpec<'a> {
    /// The facade's path.
    pub krate: &'a TokenStream,
    /// The function's name, the prefix of its parts' names.
    pub name: &'a str,
    /// The number of joints (the length of `q`, `qd`, `qdd`).
    pub dof: usize,
    /// The arithmetics to instantiate the parts in.
    pub ariths: &'a [Arith],
}

/// Emits a lowered body whose outputs are `scalars` and `lanes`, with `ret` building the
/// return value from them.
pub fn emit(
    mut l: Lowered,
    scalars: &[Id],
    lanes: &[LId],
    spec: &PartSpec,
    ret: &dyn Fn(&Outs) -> TokenStream,
) -> Body {
    let code = if l.instrs.len() <= PART {
        block(&l, ret)
    } else {
        let order = depth_first(&l, scalars, lanes);
        let mut slots: Vec<Option<Instr>> = l.instrs.drain(..).map(Some).collect();
        l.instrs = order
            .iter()
            .map(|&i| slots[i].take().expect("a permutation"))
            .collect();
        parted(&l, scalars, lanes, spec, ret)
    };
    Body {
        counts: l.counts,
        uses: l.uses,
        code,
    }
}

/// One block of `let`s.
fn block(l: &Lowered, ret: &dyn Fn(&Outs) -> TokenStream) -> Emitted {
    let mut text = String::new();
    // The token comes right before the first lane statement.
    let first_lane = l
        .instrs
        .iter()
        .position(|i| i.defs.iter().any(|d| matches!(d, Val::L(_))));
    for (i, instr) in l.instrs.iter().enumerate() {
        if first_lane == Some(i) {
            text.push_str("let simd = A::simd();\n");
        }
        text.push_str(&instr.code);
        text.push('\n');
    }
    let outs = Outs {
        scalars: l.exprs.clone(),
        lanes: l
            .lane_exprs
            .iter()
            .map(|(&id, v)| (id, format!("A::to_array({v})")))
            .collect(),
    };
    let (stmts, value) = (tokens(&text), ret(&outs));
    Emitted::Block(quote!({ #stmts #value }))
}

/// Cut points: `[0, c1, c2, ..., n]`, each part at most [`PART`] statements with the loads of
/// the values it reads from earlier parts (`reads[i]`: where the values statement `i` reads are
/// bound), each cut at the boundary of the window `[start + MIN_PART, the last allowed]` with
/// the fewest live values (the later one on ties). The loads count because each is a `let`
/// too: a part of analytical derivatives can read as many values as it computes.
pub fn cuts(live: &[usize], reads: &[Vec<usize>], n: usize) -> Vec<usize> {
    let mut cuts = vec![0];
    let mut start = 0;
    loop {
        // The longest part from `start` that stays within PART statements and loads.
        let mut loaded: rustc_hash::FxHashSet<usize> = rustc_hash::FxHashSet::default();
        let mut end = start;
        while end < n {
            let new = reads.get(end).map_or(0, |r| {
                r.iter()
                    .filter(|&&d| d < start && !loaded.contains(&d))
                    .count()
            });
            if end + 1 - start + loaded.len() + new > PART {
                break;
            }
            if let Some(r) = reads.get(end) {
                loaded.extend(r.iter().filter(|&&d| d < start));
            }
            end += 1;
        }
        if end == n {
            break;
        }
        let hi = end.clamp(start + 1, n - 1);
        let lo = (start + MIN_PART).min(hi);
        let best = (lo..=hi)
            .min_by_key(|&b| (live[b], std::cmp::Reverse(b)))
            .expect("a non-empty window");
        cuts.push(best);
        start = best;
    }
    cuts.push(n);
    cuts
}

/// A depth-first order of the statements: each output's statements right before it, operands
/// first, outputs in their order. A value is then computed close to where it is read (a body
/// part's forward-pass values just before the backward pass consumes them), not in creation
/// order, which computes a whole pass before the next one starts.
fn depth_first(l: &Lowered, scalars: &[Id], lanes: &[LId]) -> Vec<usize> {
    let mut def: HashMap<Val, usize> = HashMap::default();
    for (i, instr) in l.instrs.iter().enumerate() {
        for &d in &instr.defs {
            def.insert(d, i);
        }
    }
    let mut done = vec![false; l.instrs.len()];
    let mut order = Vec::with_capacity(l.instrs.len());
    let roots = scalars
        .iter()
        .map(|&s| Val::S(s))
        .chain(lanes.iter().map(|&v| Val::L(v)));
    for root in roots {
        let Some(&r) = def.get(&root) else { continue };
        // Iterative post-order: (statement, operands pushed).
        let mut stack = vec![(r, false)];
        while let Some((i, expanded)) = stack.pop() {
            if done[i] {
                continue;
            }
            if expanded {
                done[i] = true;
                order.push(i);
                continue;
            }
            stack.push((i, true));
            for u in l.instrs[i].uses.iter().rev() {
                let j = def[u];
                if !done[j] {
                    stack.push((j, false));
                }
            }
        }
    }
    // Statements no output reads (none, as lowering binds only what outputs need) keep their
    // place at the end.
    order.extend((0..l.instrs.len()).filter(|&i| !done[i]));
    order
}

/// Where each value is bound and last read (statement indices); values never read keep their
/// binding index.
fn intervals(l: &Lowered) -> HashMap<Val, (usize, usize)> {
    let mut span: HashMap<Val, (usize, usize)> = HashMap::default();
    for (i, instr) in l.instrs.iter().enumerate() {
        for &d in &instr.defs {
            span.insert(d, (i, i));
        }
        for u in &instr.uses {
            span.get_mut(u)
                .expect("a value is bound before it is read")
                .1 = i;
        }
    }
    span
}

/// Where the values each statement reads are bound.
fn reads(l: &Lowered, span: &HashMap<Val, (usize, usize)>) -> Vec<Vec<usize>> {
    l.instrs
        .iter()
        .map(|instr| instr.uses.iter().map(|u| span[u].0).collect())
        .collect()
}

/// `live[b]`: the number of values bound before statement `b` and read at or after it.
pub fn liveness(span: &HashMap<Val, (usize, usize)>, n: usize) -> Vec<usize> {
    let mut delta = vec![0isize; n + 2];
    for &(def, last) in span.values() {
        if last > def {
            delta[def + 1] += 1;
            delta[last + 1] -= 1;
        }
    }
    let mut live = Vec::with_capacity(n + 1);
    let mut acc = 0isize;
    for d in delta.iter().take(n + 1) {
        acc += d;
        live.push(acc as usize);
    }
    live
}

/// Scratch slots for the values that cross parts, by linear scan: a value holds its slot from
/// the part that binds it to the last part that reads it. Returns the slot of each crossing
/// value and the number of slots, for scalars and for lanes.
fn slots(
    l: &Lowered,
    span: &HashMap<Val, (usize, usize)>,
    part_of: &[usize],
) -> (HashMap<Val, usize>, usize, usize) {
    let mut slot = HashMap::default();
    // (next free slots, slots in use by [last part, slot]) per kind: 0 scalar, 1 lanes.
    let mut free: [Vec<usize>; 2] = [Vec::new(), Vec::new()];
    let mut busy: [Vec<(usize, usize)>; 2] = [Vec::new(), Vec::new()];
    let mut count = [0usize; 2];
    for instr in &l.instrs {
        for &d in &instr.defs {
            let (def, last) = span[&d];
            let (p, q) = (part_of[def], part_of[last]);
            if q == p {
                continue;
            }
            let k = matches!(d, Val::L(_)) as usize;
            // Slots whose values are read for the last time before this part are free again.
            busy[k].retain(|&(lp, s)| {
                let done = lp < p;
                if done {
                    free[k].push(s);
                }
                !done
            });
            let s = free[k].pop().unwrap_or_else(|| {
                count[k] += 1;
                count[k] - 1
            });
            busy[k].push((q, s));
            slot.insert(d, s);
        }
    }
    (slot, count[0], count[1])
}

/// A body cut into parts.
fn parted(
    l: &Lowered,
    scalars: &[Id],
    lanes: &[LId],
    spec: &PartSpec,
    ret: &dyn Fn(&Outs) -> TokenStream,
) -> Emitted {
    let layout = Layout::new(l, scalars, lanes, spec);
    let items: Vec<TokenStream> = (0..layout.parts()).map(|p| layout.part_items(p)).collect();
    let value = ret(&layout.outs(scalars, lanes));
    let drivers = spec
        .ariths
        .iter()
        .map(|&a| (a, layout.driver(a, &value)))
        .collect();
    Emitted::Parts {
        items: quote!(#(#items)*),
        drivers,
    }
}

/// Where a parted body's statements and values go: the parts' bounds, the scratch slots of the
/// values that cross parts, the output slots, and the parameters every part takes.
struct Layout<'a> {
    l: &'a Lowered,
    spec: &'a PartSpec<'a>,
    /// Where each value is bound and last read.
    span: HashMap<Val, (usize, usize)>,
    /// `[0, c1, ..., n]`.
    bounds: Vec<usize>,
    /// The part of each statement.
    part_of: Vec<usize>,
    /// The scratch slot of each crossing value (scalar `t` or lane `lt`).
    slot: HashMap<Val, usize>,
    /// The output slot of each distinct bound output (scalar `out` or lane `lout`).
    out_slot: HashMap<Val, usize>,
    lane_out: HashMap<Val, usize>,
    /// The scratch and output arrays: name, length, whether of lanes (`A::Lanes`) or of
    /// lanes unpacked (`[f64; 4]`).
    arrays: [(&'static str, usize, Elem); 4],
}

/// What an array between parts holds.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Elem {
    Scalar,
    Lanes,
    Unpacked,
}

impl<'a> Layout<'a> {
    fn new(l: &'a Lowered, scalars: &[Id], lanes: &[LId], spec: &'a PartSpec<'a>) -> Self {
        let n = l.instrs.len();
        let span = intervals(l);
        let bounds = cuts(&liveness(&span, n), &reads(l, &span), n);
        let mut part_of = vec![0usize; n];
        for (p, w) in bounds.windows(2).enumerate() {
            part_of[w[0]..w[1]].iter_mut().for_each(|x| *x = p);
        }
        let (slot, n_slots, n_lane_slots) = slots(l, &span, &part_of);
        // Output slots: each distinct bound output once.
        let mut out_slot: HashMap<Val, usize> = HashMap::default();
        for &s in scalars.iter().filter(|&&s| l.is_bound(s)) {
            let k = out_slot.len();
            out_slot.entry(Val::S(s)).or_insert(k);
        }
        let mut lane_out: HashMap<Val, usize> = HashMap::default();
        for &v in lanes {
            let k = lane_out.len();
            lane_out.entry(Val::L(v)).or_insert(k);
        }
        let arrays = [
            ("t", n_slots, Elem::Scalar),
            ("lt", n_lane_slots, Elem::Lanes),
            ("out", out_slot.len(), Elem::Scalar),
            ("lout", lane_out.len(), Elem::Unpacked),
        ];
        Layout {
            l,
            spec,
            span,
            bounds,
            part_of,
            slot,
            out_slot,
            lane_out,
            arrays,
        }
    }

    fn parts(&self) -> usize {
        self.bounds.len() - 1
    }

    /// The inputs the body reads.
    fn inputs(&self) -> Vec<proc_macro2::Ident> {
        ["q", "qd", "qdd"]
            .iter()
            .zip(self.l.uses)
            .filter(|(_, used)| *used)
            .map(|(name, _)| format_ident!("{}", name))
            .collect()
    }

    /// The parameters of a part, in the arithmetic `a`.
    fn params(&self, a: &TokenStream) -> TokenStream {
        let (krate, dof) = (self.spec.krate, Literal::usize_unsuffixed(self.spec.dof));
        let mut ps: Vec<TokenStream> = self
            .inputs()
            .iter()
            .map(|q| quote!(#q: &[f64; #dof]))
            .collect();
        if self.l.has_lanes() {
            ps.push(quote!(simd: <#a as #krate::arith::Arith>::Simd));
        }
        for &(name, len, elem) in self.arrays.iter().filter(|a| a.1 > 0) {
            let (name, len) = (format_ident!("{}", name), Literal::usize_unsuffixed(len));
            let elem = match elem {
                Elem::Lanes => quote!(<#a as #krate::arith::Arith>::Lanes),
                Elem::Unpacked => quote!([f64; 4]),
                Elem::Scalar => quote!(f64),
            };
            ps.push(quote!(#name: &mut [#elem; #len]));
        }
        quote!(#(#ps),*)
    }

    /// The arguments a part is called with.
    fn args(&self) -> Vec<TokenStream> {
        let mut args: Vec<TokenStream> = self.inputs().iter().map(|q| quote!(#q)).collect();
        if self.l.has_lanes() {
            args.push(quote!(simd));
        }
        let arrays = self.arrays.iter().filter(|a| a.1 > 0);
        args.extend(arrays.map(|a| {
            let name = format_ident!("{}", a.0);
            quote!(#name)
        }));
        args
    }

    fn name_of(&self, v: Val) -> &str {
        match v {
            Val::S(id) => &self.l.exprs[&id],
            Val::L(id) => &self.l.lane_exprs[&id],
        }
    }

    /// Part `p`'s statements. Each value bound by an earlier part is loaded once, right before
    /// the first statement here that reads it (loaded at the part's start, they would all be
    /// live at once, and spilled); each value a later part reads, and each output, is stored
    /// right after it is bound. The indices are `usize` literals: rustc then infers no integer
    /// type for them (a check of the expanded code runs 3.8% fewer instructions on alexander,
    /// 5.5% on example-robot-data's human).
    fn statements(&self, p: usize) -> TokenStream {
        let array = |v: Val| match v {
            Val::S(_) => "t",
            Val::L(_) => "lt",
        };
        let mut text = String::new();
        let mut loaded = rustc_hash::FxHashSet::default();
        // Writing into a `String` cannot fail.
        for instr in &self.l.instrs[self.bounds[p]..self.bounds[p + 1]] {
            for &u in &instr.uses {
                if self.part_of[self.span[&u].0] < p && loaded.insert(u) {
                    let (name, k, t) = (self.name_of(u), self.slot[&u], array(u));
                    writeln!(text, "let {name} = {t}[{k}usize];").unwrap();
                }
            }
            text.push_str(&instr.code);
            text.push('\n');
            for &d in &instr.defs {
                let name = self.name_of(d);
                if let Some(k) = self.slot.get(&d) {
                    writeln!(text, "{}[{k}usize] = {name};", array(d)).unwrap();
                }
                if let Some(k) = self.out_slot.get(&d) {
                    writeln!(text, "out[{k}usize] = {name};").unwrap();
                }
                if let Some(k) = self.lane_out.get(&d) {
                    writeln!(text, "lout[{k}usize] = A::to_array({name});").unwrap();
                }
            }
        }
        tokens(&text)
    }

    /// Part `p`: the generic function, and its non-inlined wrapper in each arithmetic.
    fn part_items(&self, p: usize) -> TokenStream {
        let (krate, name) = (self.spec.krate, self.spec.name);
        let n_parts = self.parts();
        let stmts = self.statements(p);
        let part = format_ident!("{}_p{}", name, p);
        let doc = format!(
            "Part {} of {n_parts} of `{name}`, in the arithmetic `A`.",
            p + 1
        );
        let sig_a = self.params(&quote!(A));
        let mut items = vec![quote! {
            #[doc = #doc]
            #[inline(always)]
            #[allow(unused_variables)]
            fn #part<A: #krate::arith::Arith>(#sig_a) {
                #stmts
            }
        }];
        let args = self.args();
        for &a in self.spec.ariths {
            let wrapper = format_ident!("{}_p{}_{}", name, p, a.suffix());
            let path = a.path(krate);
            let sig_x = self.params(&path);
            let doc = format!(
                "Part {} of {n_parts} of `{name}`, in {} arithmetic.",
                p + 1,
                a.suffix()
            );
            items.push(match a {
                Arith::Portable => quote! {
                    #[doc = #doc]
                    #[inline(never)]
                    fn #wrapper(#sig_x) {
                        Self::#part::<#path>(#(#args),*)
                    }
                },
                Arith::Fused => quote! {
                    #[doc = #doc]
                    #[doc = ""]
                    #[doc = "Safety: the CPU must have AVX2 and FMA, as `arith::fused_available()` checks."]
                    #[inline(never)]
                    #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma"))]
                    unsafe fn #wrapper(#sig_x) {
                        Self::#part::<#path>(#(#args),*)
                    }
                },
            });
        }
        quote!(#(#items)*)
    }

    /// How the value reads the outputs: from the output arrays (an output never bound, a
    /// constant or an input, as its expression).
    fn outs(&self, scalars: &[Id], lanes: &[LId]) -> Outs {
        let scalar = |s: Id| match self.out_slot.get(&Val::S(s)) {
            Some(k) => format!("out[{k}usize]"),
            None => self.l.exprs[&s].clone(),
        };
        let lane = |v: LId| format!("lout[{}usize]", self.lane_out[&Val::L(v)]);
        Outs {
            scalars: scalars.iter().map(|&s| (s, scalar(s))).collect(),
            lanes: lanes.iter().map(|&v| (v, lane(v))).collect(),
        }
    }

    /// The driver in the arithmetic `a`: the arrays, each part's wrapper in turn, the value.
    fn driver(&self, a: Arith, value: &TokenStream) -> TokenStream {
        let (krate, path) = (self.spec.krate, a.path(self.spec.krate));
        let mut stmts = Vec::new();
        if self.l.has_lanes() {
            stmts.push(quote!(let simd = <#path as #krate::arith::Arith>::simd();));
        }
        for &(name, len, elem) in self.arrays.iter().filter(|a| a.1 > 0) {
            let (name, len) = (format_ident!("{}", name), Literal::usize_unsuffixed(len));
            stmts.push(match elem {
                Elem::Scalar => quote!(let #name = &mut [0.0f64; #len];),
                Elem::Lanes => quote!(
                    let #name = &mut [<#path as #krate::arith::Arith>::lanes(simd, [0.0; 4]); #len];
                ),
                Elem::Unpacked => quote!(let #name = &mut [[0.0f64; 4]; #len];),
            });
        }
        let args = self.args();
        for p in 0..self.parts() {
            let wrapper = format_ident!("{}_p{}_{}", self.spec.name, p, a.suffix());
            stmts.push(match a {
                Arith::Portable => quote!(Self::#wrapper(#(#args),*);),
                // SAFETY: the fused driver runs only where `arith::fused_available()`.
                Arith::Fused => quote!(unsafe { Self::#wrapper(#(#args),*) };),
            });
        }
        quote!({ #(#stmts)* #value })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuts_fall_where_fewest_values_are_live() {
        // 4000 statements; a quiet point (one live value) at 1200 and at 2600.
        let n = 4000;
        let live: Vec<usize> = (0..=n)
            .map(|b| if b == 1200 || b == 2600 { 1 } else { 50 })
            .collect();
        let c = cuts(&live, &[], n);
        assert_eq!(c, vec![0, 1200, 2600, n]);
        for w in c.windows(2) {
            assert!(w[1] - w[0] <= PART);
        }
        // Without quiet points, the longest parts allowed.
        let flat = vec![7; n + 1];
        assert_eq!(cuts(&flat, &[], n), vec![0, 1500, 3000, n]);
        // A body that fits is one part.
        assert_eq!(cuts(&flat[..PART + 1], &[], PART), vec![0, PART]);
    }

    #[test]
    fn loads_count_towards_a_part() {
        // 4000 statements, each from 1000 on reading a value bound before 1000: the second
        // part loads one value per statement, so it holds 750 statements (and 750 loads).
        let n = 4000;
        let flat = vec![7; n + 1];
        let reads: Vec<Vec<usize>> = (0..n)
            .map(|i| if i >= 1000 { vec![i - 1000] } else { vec![] })
            .collect();
        let c = cuts(&flat, &reads, n);
        assert_eq!(c[1], 1500);
        assert_eq!(c[2], 2250);
        for w in c.windows(2) {
            let loads = (w[0]..w[1])
                .filter(|&i| reads[i].iter().any(|&d| d < w[0]))
                .count();
            assert!(w[1] - w[0] + loads <= PART, "{w:?}: {loads} loads");
        }
    }

    #[test]
    fn liveness_counts_values_across_each_boundary() {
        let mut span = HashMap::default();
        span.insert(Val::S(10), (0, 3)); // live across boundaries 1, 2, 3
        span.insert(Val::S(11), (1, 2)); // across 2
        span.insert(Val::L(0), (2, 2)); // read nowhere after its binding
        assert_eq!(liveness(&span, 4), vec![0, 1, 2, 1, 0]);
    }
}
