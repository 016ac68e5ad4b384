//! # climb-sim
//!
//! A rigid-body simulator of magnetic-footed climbing robots: free-flyer dynamics from
//! `magneto-model`, exact Coulomb friction cones, switchable magnetic adhesion, panels, slopes
//! and non-coplanar structures, and the sensors a controller may read.
//!
//! Work in progress: see issue "climb-sim".
#![warn(missing_docs)]
