//! The `gait_model!` compiler.
//!
//! A small compiler, one module per stage:
//! `args` (macro arguments) -> `load` (URDF via urdf-rs, DH tables via TOML, OpenSim models) ->
//! `ir` (validated kinematic tree; these two in the `gaitgen-ir` crate, which the run-time
//! model reader shares) -> `sym` (hash-consed expression graph) -> `algo` (kinematics, RNEA, ZMP
//! and their derivatives built on the graph) -> `emit` (straight-line Rust).
//!
//! Use it through the `gaitgen` facade crate, which documents the generated API.

mod algo;
mod args;
mod emit;
mod sym;

use gaitgen_ir::{error, ir, load};

use proc_macro2::TokenStream;
use quote::quote;
use std::path::{Path, PathBuf};

/// Compiles a URDF, Denavit-Hartenberg or OpenSim model into straight-line kinematics and
/// dynamics.
///
/// `gait_model!("models/biped4.urdf")`, `gait_model!("models/biped4.dh.toml")`,
/// `gait_model!("robot.urdf", name = Robot, gravity = [0.0, 0.0, -9.81])`.
/// See the `gaitgen` crate for the generated API.
#[proc_macro]
pub fn gait_model(input: proc_macro::TokenStream) -> proc_macro::TokenStream {
    let args = syn::parse_macro_input!(input as args::Args);
    match expand(&args) {
        Ok(tokens) => tokens.into(),
        Err(e) => e.to_compile_error().into(),
    }
}

fn expand(args: &args::Args) -> syn::Result<TokenStream> {
    let dir = std::env::var_os("CARGO_MANIFEST_DIR")
        .map(PathBuf::from)
        .unwrap_or_default();
    let path = dir.join(args.path.value());
    let krate = match &args.krate {
        Some(path) => quote!(#path),
        None => quote!(::gaitgen),
    };
    let model = compile(&path, args, &krate)?;
    let tracked = path.to_string_lossy().into_owned();
    Ok(quote! {
        // Makes the build depend on the model file: editing it re-expands the macro.
        const _: &[u8] = include_bytes!(#tracked);
        #model
    })
}

/// Loads, validates and compiles the model at `path` (every error spanned on the path literal).
fn compile(path: &Path, args: &args::Args, krate: &TokenStream) -> syn::Result<TokenStream> {
    let span = args.path.span();
    let file = args.path.value();
    let err = |e: error::Error| syn::Error::new(span, format!("gait_model!: {file}: {e}"));
    let raw = load::load(path).map_err(err)?;
    // A file's gravity (a DH table's) is in its base frame, which a re-rooted tree leaves: there
    // gravity is the option's, or -z of the new root's frame.
    let file_gravity = raw.gravity.filter(|_| args.root.is_none());
    let gravity = match (args.gravity, file_gravity) {
        (Some((_, gspan)), Some(_)) => {
            return Err(syn::Error::new(
                gspan,
                format!("gait_model!: {file} gives gravity already; remove the `gravity` option"),
            ))
        }
        (Some((g, _)), None) | (None, Some(g)) => g,
        (None, None) => gaitgen_ir::DEFAULT_GRAVITY,
    };
    let root = match &args.root {
        Some(r) => Some(
            raw.link_named(&r.value())
                .map_err(|e| syn::Error::new(r.span(), format!("gait_model!: {file}: {e}")))?,
        ),
        None => None,
    };
    let tree = ir::Tree::build(&raw, gravity, args.mimic, root).map_err(err)?;
    let ty = match &args.name {
        Some(name) => name.clone(),
        None => syn::Ident::new(&emit::type_name(&tree.name), proc_macro2::Span::call_site()),
    };
    let how = match &args.derivatives {
        Some((d, value)) => {
            // Where the analytical derivatives do not apply, the error points at the option.
            if *d == algo::Derivatives::Analytical {
                if let Some(joint) = algo::rnea_derivatives::curved(&mut sym::Graph::new(), &tree) {
                    let e = algo::analytical_not_covered(&joint);
                    return Err(syn::Error::new(
                        value.span(),
                        format!("gait_model!: {file}: {e}"),
                    ));
                }
            }
            *d
        }
        None => algo::Derivatives::Auto,
    };
    let program = algo::Program::build(tree, args.fused, how).map_err(err)?;
    emit::model(&program, &ty, krate, args.fused)
        .map_err(|e| syn::Error::new(span, format!("gait_model!: {file}: {e}")))
}

#[cfg(test)]
mod snapshots {
    //! Snapshots of the generated code: read them, they are the code users inspect.

    use super::*;

    /// Expands a model from the workspace, pretty-printed, without the file-tracking item.
    pub(crate) fn expand_model(rel: &str) -> String {
        expand_with(rel, "")
    }

    /// [`expand_model`] with extra macro options (`", fused = false"`).
    fn expand_with(rel: &str, options: &str) -> String {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let args: args::Args =
            syn::parse_str(&format!("{rel:?}{options}")).expect("valid arguments");
        let tokens = compile(&root.join(rel), &args, &quote!(::gaitgen)).expect("model compiles");
        let file: syn::File = syn::parse2(tokens).expect("generated code parses");
        prettyplease::unparse(&file)
    }

    #[test]
    fn biped4_urdf() {
        insta::assert_snapshot!(expand_model("models/biped4.urdf"));
    }

    #[test]
    fn tree3d_urdf() {
        insta::assert_snapshot!(expand_model("tests/models/tree3d.urdf"));
    }

    /// A large model's form, in excerpts: the fused driver of humanoid36's `rnea_derivatives`
    /// (scratch arrays, then its lane parts in turn) and the head of its first lane part.
    #[test]
    fn humanoid36_parts_excerpt() {
        let s = expand_model("tests/models/humanoid36.urdf");
        let excerpt = |start: &str, lines: usize| {
            let i = s.find(start).unwrap_or_else(|| panic!("no `{start}`"));
            s[i..].lines().take(lines).collect::<Vec<_>>().join("\n")
        };
        insta::assert_snapshot!(format!(
            "{}\n    ...\n{}\n    ...",
            excerpt("    unsafe fn rnea_derivatives_fused(", 48),
            excerpt("    fn rnea_derivatives_lanes_p0<A", 60)
        ));
    }

    #[test]
    fn fused_false_emits_the_portable_arithmetic_only() {
        let both = expand_model("models/biped4.urdf");
        let portable = expand_with("models/biped4.urdf", ", fused = false");
        for absent in ["unsafe", "target_feature", "Fused", "fused_available"] {
            assert!(
                both.contains(absent),
                "the default expansion has `{absent}`"
            );
            assert!(
                !portable.contains(absent),
                "`fused = false` still has `{absent}`"
            );
        }
        assert!(portable.contains("Self::rnea_with::<::gaitgen::arith::Portable>(q, qd, qdd)"));
        assert!(
            !portable.contains("_lanes"),
            "`fused = false` still has lane bodies"
        );
    }

    #[test]
    fn fused_jacobians_run_in_lanes_of_four_joints() {
        let b4 = expand_model("models/biped4.urdf");
        // The fused instantiation of the three-family Jacobians is their lane body.
        for f in ["rnea_derivatives", "zmp_derivatives"] {
            let call = format!("Self::{f}_lanes::<::gaitgen::arith::Fused>(q, qd, qdd)");
            assert!(b4.contains(&call), "{f}");
        }
        // Single-family Jacobians stay scalar.
        assert!(!b4.contains("mass_matrix_lanes") && !b4.contains("frame_jacobian_lanes"));
        // Five joints: two chunks per row, unpacked into the rows of the matrices.
        let b5 = expand_model("tests/models/biped5.dh.toml");
        assert!(b5.contains("fn rnea_derivatives_lanes"));
        assert!(b5.contains("let dq4_1 = A::to_array("));
        assert!(b5.contains("dq4_1[0]]") && !b5.contains("dq4_1[1]"));
        // tree3d's lane bodies are too large for one block: parts, instantiated fused only.
        let t3 = expand_model("tests/models/tree3d.urdf");
        assert!(t3.contains("unsafe fn rnea_derivatives_lanes_p1_fused("));
        assert!(!t3.contains("rnea_derivatives_lanes_p0_portable"));
        assert!(t3.contains("fn rnea_derivatives_p1_portable("));
    }
}

#[cfg(test)]
mod expansion_time {
    /// Expansion of a 36-joint humanoid with all derivatives, in the unoptimised build that
    /// downstream crates get. Printed, not asserted: performance is measured, not tested.
    #[test]
    fn humanoid36_expands() {
        use super::*;
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let rel = "tests/models/humanoid36.urdf";
        let args: args::Args = syn::parse_str(&format!("{rel:?}")).expect("valid arguments");
        let t0 = std::time::Instant::now();
        let tokens = compile(&root.join(rel), &args, &quote!(::gaitgen)).expect("model compiles");
        let elapsed = t0.elapsed();
        let text = tokens.to_string();
        eprintln!(
            "humanoid36: expanded in {elapsed:.2?}, {} bytes of tokens",
            text.len()
        );
        assert!(text.contains("GaitModel < 36 > for Humanoid36"));
        // Large bodies keep the fast form: parts of `let`s in both arithmetics, the fused ones
        // compiled for AVX2 and FMA with multiply-adds.
        for part in [
            "rnea_p1_portable",
            "rnea_p1_fused",
            "rnea_derivatives_p1_portable",
            "rnea_derivatives_lanes_p1_fused",
            "mass_matrix_p1_portable",
            "mass_matrix_p1_fused",
            "zmp_derivatives_p1_portable",
            "zmp_derivatives_p1_fused",
        ] {
            assert!(text.contains(&format!("fn {part} (")), "no part `{part}`");
        }
        assert!(text.contains("A :: mul_add ("));
    }
}
