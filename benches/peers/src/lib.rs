//! Empty: the code of this package is its bench target, `benches/peers.rs` (a cargo
//! package needs a library or binary target beside its benches).
