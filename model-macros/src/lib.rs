//! `limb_model!`: declare a planar limb, get its mechanics derived at compile time.
use proc_macro::TokenStream;

#[proc_macro]
pub fn limb_model(_input: TokenStream) -> TokenStream {
    TokenStream::new()
}
