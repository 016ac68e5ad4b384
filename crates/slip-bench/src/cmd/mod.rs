//! One module per subcommand.

pub mod all;
pub mod climb;
pub mod model;
pub mod plan;
pub mod replay;
pub mod status;
pub mod steps;
pub mod sweep;
pub mod table3;
