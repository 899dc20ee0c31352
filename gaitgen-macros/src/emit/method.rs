//! One method of the `GaitModel` impl, and its instantiations in the two arithmetics.
//!
//! The method calls the fused instantiation, `NAME_fused` (compiled for AVX2 and FMA on
//! x86-64), when `arith::fused_available()`, else the portable one. A small body is one generic
//! function `NAME_with::<A>` instantiated twice; a parted body brings its parts and a driver per
//! arithmetic ([`super::parts`]). A Jacobian's fused code may be a body of its own, in lanes
//! (`NAME_lanes`).

use super::parts::{Arith, Body, Emitted};
use proc_macro2::TokenStream;
use quote::{format_ident, quote, ToTokens};

/// The signature of a method.
pub struct Signature<'a> {
    /// The facade's path.
    pub krate: &'a TokenStream,
    /// The method's name.
    pub name: &'a str,
    /// Its parameters after `&self`.
    pub params: TokenStream,
    /// Its return type.
    pub ret: TokenStream,
}

impl Signature<'_> {
    /// The argument names, from `name: type, ...`.
    fn args(&self) -> Vec<TokenStream> {
        let parsed: syn::punctuated::Punctuated<syn::PatType, syn::Token![,]> =
            syn::parse::Parser::parse2(
                syn::punctuated::Punctuated::parse_terminated,
                self.params.clone(),
            )
            .expect("generated parameter lists parse");
        parsed.iter().map(|p| p.pat.to_token_stream()).collect()
    }

    /// `body` as the generic item `NAME_SUFFIX<A>`, and the call of it in each arithmetic.
    fn generic_item(&self, suffix: &str, doc: &str, block: &TokenStream) -> (TokenStream, Calls) {
        let (krate, params, ret) = (self.krate, &self.params, &self.ret);
        let ident = format_ident!("{}_{}", self.name, suffix);
        let args = self.args();
        let (krate_c, ident_c) = (krate.clone(), ident.clone());
        let call = move |a: Arith| {
            let path = a.path(&krate_c);
            quote!(Self::#ident_c::<#path>(#(#args),*))
        };
        let item = quote! {
            #[doc = #doc]
            #[inline(always)]
            fn #ident<A: #krate::arith::Arith>(#params) -> #ret #block
        };
        (item, Box::new(call))
    }

    /// The items of a body and how each arithmetic calls it.
    fn instantiate(&self, body: &Body, suffix: &str, doc: &str) -> (TokenStream, Calls) {
        match &body.code {
            Emitted::Block(block) => self.generic_item(suffix, doc, block),
            Emitted::Parts { items, drivers, .. } => {
                let drivers = drivers.clone();
                (items.clone(), Box::new(move |a| drivers[&a].clone()))
            }
        }
    }
}

/// The expression that computes a body in an arithmetic.
type Calls = Box<dyn Fn(Arith) -> TokenStream>;

/// The inherent items and the trait method of one method: `scalar` computes it in the portable
/// arithmetic (and in the fused one, unless `lanes` does), with `fused` whether the fused
/// instantiation is emitted at all (`gait_model!(.., fused = false)` omits it).
pub fn method(
    sig: &Signature,
    scalar: &Body,
    lanes: Option<&Body>,
    fused: bool,
) -> (TokenStream, TokenStream) {
    let (krate, name, params, ret) = (sig.krate, sig.name, &sig.params, &sig.ret);
    let ident = format_ident!("{}", name);
    let doc_with = format!("`{name}` in the arithmetic `A` (see `gaitgen::arith`).");
    let (items, scalar_calls) = sig.instantiate(scalar, "with", &doc_with);
    if !fused {
        // `fused = false`: the portable instantiation only, and no `unsafe`.
        let call = scalar_calls(Arith::Portable);
        return (items, quote!(fn #ident(&self, #params) -> #ret { #call }));
    }
    // A Jacobian's fused code carries four derivatives to a lane (`NAME_lanes`).
    let (lanes_items, fused_call) = match lanes {
        Some(lanes) => {
            let doc = format!(
                "`{name}` with the derivatives four inputs at a time, in the lanes of `A`."
            );
            let (items, calls) = sig.instantiate(lanes, "lanes", &doc);
            (items, calls(Arith::Fused))
        }
        None => (quote!(), scalar_calls(Arith::Fused)),
    };
    let portable_call = scalar_calls(Arith::Portable);
    let fused_fn = format_ident!("{}_fused", name);
    let doc_fused = format!(
        "`{name}` in fused arithmetic, compiled for AVX2 and FMA (on x86-64). \
         Safety: the CPU must have them, as `arith::fused_available()` checks."
    );
    let args = sig.args();
    (
        quote! {
            #items

            #lanes_items

            #[doc = #doc_fused]
            #[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma"))]
            unsafe fn #fused_fn(#params) -> #ret {
                #fused_call
            }
        },
        quote! {
            fn #ident(&self, #params) -> #ret {
                if #krate::arith::fused_available() {
                    return unsafe { Self::#fused_fn(#(#args),*) };
                }
                #portable_call
            }
        },
    )
}
