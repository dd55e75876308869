//! One advisory lock file per key (flock via std `File::lock`): a second run on the same key
//! waits and then reuses the result; different keys never block each other. The OS releases the
//! lock when the holder dies, so a SIGKILLed run never leaves a key locked.

use std::fs::{self, File, OpenOptions};
use std::path::Path;

use super::error::EngineError;

/// A held lock; released on drop.
#[derive(Debug)]
pub struct KeyLock {
    _file: File,
}

fn open(path: &Path) -> Result<File, EngineError> {
    if let Some(dir) = path.parent() {
        fs::create_dir_all(dir).map_err(EngineError::io("creating lock folder", dir))?;
    }
    OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(path)
        .map_err(EngineError::io("opening lock file", path))
}

impl KeyLock {
    /// Takes the lock, waiting for another holder if there is one. Returns whether it waited.
    pub fn acquire(path: &Path) -> Result<(Self, bool), EngineError> {
        let file = open(path)?;
        match file.try_lock() {
            Ok(()) => Ok((Self { _file: file }, false)),
            Err(std::fs::TryLockError::WouldBlock) => {
                file.lock()
                    .map_err(EngineError::io("waiting for lock", path))?;
                Ok((Self { _file: file }, true))
            }
            Err(std::fs::TryLockError::Error(e)) => Err(EngineError::io("locking", path)(e)),
        }
    }

    /// Takes the lock only if nobody holds it.
    pub fn try_acquire(path: &Path) -> Result<Option<Self>, EngineError> {
        let file = open(path)?;
        match file.try_lock() {
            Ok(()) => Ok(Some(Self { _file: file })),
            Err(std::fs::TryLockError::WouldBlock) => Ok(None),
            Err(std::fs::TryLockError::Error(e)) => Err(EngineError::io("locking", path)(e)),
        }
    }
}
