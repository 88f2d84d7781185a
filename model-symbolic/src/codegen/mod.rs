//! Layer 3, code generation: straight-line programs (`program`), lowering expressions to
//! them (`lower`), building a model's programs from its mechanics (`compile`), the
//! register machines that run them at run time (`machine`), the reference interpreter
//! (`interpret`), and the kneed walker's numeric functions (`kneed_functions`). Built on
//! the algebra and the mechanics.

pub mod compile;
pub mod interpret;
pub mod kneed_functions;
pub mod lower;
pub mod machine;
pub mod program;
