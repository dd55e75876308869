//! One named config entry that serialises as the one-entry map `{name: value}`, so a stage's
//! key params keep the entry under its config path (`goals.con`, `eval.walk`) and `why` names
//! a change by it, while the stage reads the value without looking it up.

use serde::ser::{Serialize, SerializeMap, Serializer};

/// A config entry with its name, serialised as `{name: value}`.
#[derive(Debug, Clone, PartialEq)]
pub struct Named<T> {
    /// The entry's key in its config table.
    pub name: String,
    /// The entry.
    pub value: T,
}

impl<T> Named<T> {
    /// The entry `value` under `name`.
    pub fn new(name: impl Into<String>, value: T) -> Self {
        Self {
            name: name.into(),
            value,
        }
    }
}

impl<T: Serialize> Serialize for Named<T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(1))?;
        map.serialize_entry(&self.name, &self.value)?;
        map.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    #[test]
    fn serialises_as_the_one_entry_map_it_replaces() {
        let named = Named::new("walk", vec![1.0, 2.0]);
        let map = BTreeMap::from([("walk".to_string(), vec![1.0, 2.0])]);
        assert_eq!(
            serde_json::to_value(&named).unwrap(),
            serde_json::to_value(&map).unwrap()
        );
    }
}
