//! One module per subcommand.

pub mod climb;
pub mod model;
pub mod plan;
pub mod status;
pub mod steps;
pub mod table3;
