//! Stage 1a: the macro's arguments.
//!
//! `gait_model!("path/to/model.urdf", name = Ident, root = "left_sole_link",
//! gravity = [gx, gy, gz], mimic = true, fused = false, derivatives = "analytical",
//! crate = ::my_crate::gaitgen)`

use proc_macro2::Span;
use syn::ext::IdentExt;
use syn::parse::{Parse, ParseStream};
use syn::{Ident, LitStr, Token};

pub use crate::algo::Derivatives;

/// Parsed macro arguments.
pub struct Args {
    /// The model file, relative to the invoking crate's `CARGO_MANIFEST_DIR`.
    pub path: LitStr,
    /// Name of the generated type (default: the robot name in UpperCamelCase).
    pub name: Option<Ident>,
    /// The link to root the tree at (the stance foot), if not the file's root link.
    pub root: Option<LitStr>,
    /// Gravity in the root frame, with the span of the option.
    pub gravity: Option<([f64; 3], Span)>,
    /// Honour URDF `<mimic>` (default: mimic joints are independent coordinates).
    pub mimic: bool,
    /// Also emit the fused (FMA, AVX2) instantiation and its run-time dispatch (default). With
    /// `fused = false` only the portable arithmetic is emitted: half the code to compile, no
    /// `unsafe` or target-feature code in the expansion, the same results on every machine.
    pub fused: bool,
    /// How the Jacobians along q and qd are built, with the option's value (default: the way
    /// with fewer operations, per function).
    pub derivatives: Option<(Derivatives, LitStr)>,
    /// The path generated code names the runtime by (default `::gaitgen`): for crates that
    /// re-export gaitgen, `crate = ::my_robots::gaitgen`.
    pub krate: Option<syn::Path>,
}

fn number(input: ParseStream<'_>) -> syn::Result<f64> {
    let neg = input.parse::<Option<Token![-]>>()?.is_some();
    let lookahead = input.lookahead1();
    let v = if lookahead.peek(syn::LitFloat) {
        input.parse::<syn::LitFloat>()?.base10_parse::<f64>()?
    } else if lookahead.peek(syn::LitInt) {
        input.parse::<syn::LitInt>()?.base10_parse::<f64>()?
    } else {
        return Err(lookahead.error());
    };
    Ok(if neg { -v } else { v })
}

impl Parse for Args {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let path: LitStr = input.parse()?;
        let mut args = Args {
            path,
            name: None,
            root: None,
            gravity: None,
            mimic: false,
            fused: true,
            derivatives: None,
            krate: None,
        };
        while !input.is_empty() {
            input.parse::<Token![,]>()?;
            if input.is_empty() {
                break;
            }
            // `crate` is a keyword: read any identifier.
            let key = Ident::parse_any(input)?;
            input.parse::<Token![=]>()?;
            match key.to_string().as_str() {
                "name" => {
                    if args.name.is_some() {
                        return Err(syn::Error::new(key.span(), "`name` given twice"));
                    }
                    args.name = Some(input.parse()?);
                }
                "gravity" => {
                    if args.gravity.is_some() {
                        return Err(syn::Error::new(key.span(), "`gravity` given twice"));
                    }
                    let content;
                    let bracket = syn::bracketed!(content in input);
                    let mut g = Vec::new();
                    while !content.is_empty() {
                        g.push(number(&content)?);
                        if content.is_empty() {
                            break;
                        }
                        content.parse::<Token![,]>()?;
                    }
                    let g: [f64; 3] = g.try_into().map_err(|_| {
                        syn::Error::new(bracket.span.join(), "`gravity` takes three numbers")
                    })?;
                    args.gravity = Some((g, key.span()));
                }
                "root" => {
                    if args.root.is_some() {
                        return Err(syn::Error::new(key.span(), "`root` given twice"));
                    }
                    args.root = Some(input.parse()?);
                }
                "mimic" => {
                    args.mimic = input.parse::<syn::LitBool>()?.value;
                }
                "fused" => {
                    args.fused = input.parse::<syn::LitBool>()?.value;
                }
                "derivatives" => {
                    if args.derivatives.is_some() {
                        return Err(syn::Error::new(key.span(), "`derivatives` given twice"));
                    }
                    let value: LitStr = input.parse()?;
                    let d = match value.value().as_str() {
                        "auto" => Derivatives::Auto,
                        "analytical" => Derivatives::Analytical,
                        "sweeps" => Derivatives::Sweeps,
                        other => {
                            return Err(syn::Error::new(
                                value.span(),
                                format!(
                                    "unknown derivatives `{other}` (expected \"auto\", \
                                     \"analytical\" or \"sweeps\")"
                                ),
                            ))
                        }
                    };
                    args.derivatives = Some((d, value));
                }
                "crate" => {
                    if args.krate.is_some() {
                        return Err(syn::Error::new(key.span(), "`crate` given twice"));
                    }
                    args.krate = Some(input.parse()?);
                }
                other => {
                    return Err(syn::Error::new(
                        key.span(),
                        format!(
                        "unknown option `{other}` (expected `name`, `root`, `gravity`, `mimic`, \
                         `fused`, `derivatives` or `crate`)"
                    ),
                    ))
                }
            }
        }
        Ok(args)
    }
}
