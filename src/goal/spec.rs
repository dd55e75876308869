//! A policy's goal representation as written in `[goals]` and stored in `train.json`: a preset
//! name (`"con"`) or a table `{ blocks = [...], contact_horizon = K }`, decoded straight into the
//! blocks the feature writer uses, so the config, the dataset and a checkpoint's record share
//! one type.

use std::fmt;

use serde::de::{self, MapAccess, Visitor};
use serde::ser::SerializeStruct;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::block::GoalBlock;

/// The paper's four goal representations, usable as `name = "preset"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GoalPreset {
    /// `contact`.
    Con,
    /// `velocity + gait + phase` (the paper's Vel.+Gait).
    VelGait,
    /// `velocity + gait + phase + contact`.
    VelGaitCon,
    /// `contact + gait`.
    ConGait,
}

impl GoalPreset {
    /// All preset names, as accepted in TOML.
    pub const NAMES: &'static [&'static str] = &["con", "vel_gait", "vel_gait_con", "con_gait"];

    /// The preset called `name`, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "con" => GoalPreset::Con,
            "vel_gait" => GoalPreset::VelGait,
            "vel_gait_con" => GoalPreset::VelGaitCon,
            "con_gait" => GoalPreset::ConGait,
            _ => return None,
        })
    }

    /// The goal this preset stands for (one contact switch per foot).
    pub fn spec(self) -> GoalSpec {
        let c = GoalBlock::Contact { horizon: 1 };
        let blocks = match self {
            GoalPreset::Con => vec![c],
            GoalPreset::VelGait => vec![GoalBlock::Velocity, GoalBlock::Gait, GoalBlock::Phase],
            GoalPreset::VelGaitCon => {
                vec![GoalBlock::Velocity, GoalBlock::Gait, GoalBlock::Phase, c]
            }
            GoalPreset::ConGait => vec![c, GoalBlock::Gait],
        };
        GoalSpec { blocks }
    }
}

/// The blocks of the preset called `name`, if any.
pub fn preset(name: &str) -> Option<Vec<GoalBlock>> {
    GoalPreset::from_name(name).map(|p| p.spec().blocks)
}

/// A policy's goal: feature blocks, concatenated in this order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GoalSpec {
    /// The blocks; a `contact` block carries the table's `contact_horizon`.
    pub blocks: Vec<GoalBlock>,
}

impl GoalSpec {
    /// Upcoming switches per foot in the `contact` block (1 when there is none, as in TOML);
    /// the switches the planner must publish are [`GoalBlock::switches_read`].
    pub fn contact_horizon(&self) -> usize {
        self.blocks
            .iter()
            .find_map(|b| match b {
                GoalBlock::Contact { horizon } => Some(*horizon),
                _ => None,
            })
            .unwrap_or(DEFAULT_CONTACT_HORIZON)
    }

    /// Whether a block of `block`'s kind is present (a `contact` block of any horizon).
    pub fn has(&self, block: GoalBlock) -> bool {
        self.blocks.iter().any(|b| b.name() == block.name())
    }
}

const DEFAULT_CONTACT_HORIZON: usize = 1;

/// One block name in a table's `blocks`, resolved once the horizon is known.
struct BlockName(String);

impl<'de> Deserialize<'de> for BlockName {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        if GoalBlock::parse(&name, DEFAULT_CONTACT_HORIZON).is_none() {
            return Err(de::Error::unknown_variant(&name, GoalBlock::NAMES));
        }
        Ok(BlockName(name))
    }
}

/// The explicit-table form of a goal, decoded by the derive (keeps `deny_unknown_fields`).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GoalTable {
    blocks: Vec<BlockName>,
    contact_horizon: Option<usize>,
}

impl GoalTable {
    fn into_spec<E: de::Error>(self) -> Result<GoalSpec, E> {
        let has_contact = self.blocks.iter().any(|b| b.0 == "contact");
        if self.contact_horizon.is_some() && !has_contact {
            return Err(E::custom(
                "contact_horizon is set but `blocks` has no `contact` block to apply it to",
            ));
        }
        let k = self.contact_horizon.unwrap_or(DEFAULT_CONTACT_HORIZON);
        let blocks = self
            .blocks
            .iter()
            .map(|b| {
                GoalBlock::parse(&b.0, k).ok_or_else(|| E::unknown_variant(&b.0, GoalBlock::NAMES))
            })
            .collect::<Result<_, E>>()?;
        Ok(GoalSpec { blocks })
    }
}

impl<'de> Deserialize<'de> for GoalSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = GoalSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(
                    f,
                    "a preset name ({}) or a table {{ blocks = [...] }}",
                    GoalPreset::NAMES.join(", ")
                )
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<GoalSpec, E> {
                GoalPreset::from_name(s)
                    .map(GoalPreset::spec)
                    .ok_or_else(|| E::unknown_variant(s, GoalPreset::NAMES))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<GoalSpec, A::Error> {
                GoalTable::deserialize(de::value::MapAccessDeserializer::new(map))?.into_spec()
            }
        }
        d.deserialize_any(V)
    }
}

/// Always the table form, so equal goals serialise equally whether written as a preset or not;
/// `contact_horizon` only beside a `contact` block, the one place it is accepted.
impl Serialize for GoalSpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let names: Vec<&str> = self.blocks.iter().map(GoalBlock::name).collect();
        let contact = self.has(GoalBlock::Contact { horizon: 1 });
        let mut t = s.serialize_struct("GoalSpec", 1 + usize::from(contact))?;
        t.serialize_field("blocks", &names)?;
        if contact {
            t.serialize_field("contact_horizon", &self.contact_horizon())?;
        }
        t.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(json: &str) -> Result<GoalSpec, serde_json::Error> {
        serde_json::from_str(json)
    }

    #[test]
    fn presets_and_tables_decode_to_the_same_blocks_and_round_trip() {
        let preset = parse(r#""con_gait""#).unwrap();
        let table = parse(r#"{"blocks": ["contact", "gait"]}"#).unwrap();
        assert_eq!(preset, table);
        assert_eq!(
            preset.blocks,
            vec![GoalBlock::Contact { horizon: 1 }, GoalBlock::Gait]
        );
        let k3 = parse(r#"{"blocks": ["velocity", "contact"], "contact_horizon": 3}"#).unwrap();
        assert_eq!(k3.blocks[1], GoalBlock::Contact { horizon: 3 });
        assert_eq!(k3.contact_horizon(), 3);
        for spec in [preset, k3, parse(r#""vel_gait""#).unwrap()] {
            let text = serde_json::to_string(&spec).unwrap();
            assert_eq!(parse(&text).unwrap(), spec, "{text}");
        }
    }

    #[test]
    fn every_block_name_parses_and_names_itself() {
        for name in GoalBlock::NAMES {
            let b = GoalBlock::parse(name, 2).unwrap();
            assert_eq!(b.name(), *name);
        }
    }

    #[test]
    fn a_horizon_without_a_contact_block_and_unknown_names_are_refused() {
        let e = parse(r#"{"blocks": ["velocity"], "contact_horizon": 2}"#).unwrap_err();
        assert!(e.to_string().contains("no `contact` block"), "{e}");
        let e = parse(r#"{"blocks": ["velocty"]}"#).unwrap_err();
        assert!(e.to_string().contains("velocity"), "{e}");
        let e = parse(r#""vel_giat""#).unwrap_err();
        assert!(e.to_string().contains("vel_gait"), "{e}");
    }
}
