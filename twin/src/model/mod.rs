//! placeholder, owned by the model helper
