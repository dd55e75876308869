//! Experiment configuration: schema, loading with extends and --set, error spans.
//!
//! ```no_run
//! let resolved = gaitlab::config::load(std::path::Path::new("experiments/smoke.toml"), &[
//!     "network.hidden=[512, 512]".to_string(),
//! ])?;
//! println!("{}", resolved.config.experiment.name);
//! println!("{}", resolved.provenance.get("network.hidden")); // --set network.hidden=[512, 512]
//! # Ok::<(), gaitlab::config::ConfigError>(())
//! ```

pub mod error;
pub mod loading;
pub mod resolved;
pub mod schema;
pub mod spans;
pub mod suggest;
pub mod validate;

pub use error::{ConfigError, Diagnostic, Location, Origin};
pub use loading::load;
pub use resolved::{Provenance, Resolved};
pub use schema::Config;
