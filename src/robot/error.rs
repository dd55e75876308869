//! Errors of the robot module: URDF parsing, model building and robot.toml loading.

use std::path::PathBuf;

/// Everything that can go wrong while reading a robot description or building its model.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file that failed.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// The URDF is not well-formed XML.
    #[error("URDF {origin}: XML error: {message}")]
    Xml {
        /// File name or "<string>".
        origin: String,
        /// The XML parser's message.
        message: String,
    },
    /// The URDF is well-formed XML but violates what a URDF must contain.
    #[error("URDF {origin}: {element} '{name}': {message}")]
    Urdf {
        /// File name or "<string>".
        origin: String,
        /// Which element kind (link, joint, robot, ...).
        element: String,
        /// Name of the element, empty when it has none.
        name: String,
        /// What is wrong, with the expected and found values.
        message: String,
    },
    /// The robot.toml file could not be parsed into a description.
    #[error("{path}: {message}")]
    Toml {
        /// The robot.toml path.
        path: PathBuf,
        /// The parser's message, including the key and position.
        message: String,
    },
    /// The robot.toml parses but disagrees with itself or with the URDF.
    #[error("{path}: key `{key}`: {message}")]
    Description {
        /// The robot.toml path.
        path: PathBuf,
        /// The offending key (dotted path).
        key: String,
        /// What was expected and what was found.
        message: String,
    },
    /// A configuration given by the user has the wrong size or non-finite values.
    #[error("configuration: expected {expected}, got {got}")]
    Configuration {
        /// What was expected.
        expected: String,
        /// What was given.
        got: String,
    },
}
