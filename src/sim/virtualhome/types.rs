//! The simulator's enums: object states, relations and properties, with the
//! names the official `environment.py` gives them.

use serde::{Serialize, Serializer};

macro_rules! named_enum {
    ($(#[$m:meta])* $name:ident { $($v:ident = $s:literal),* $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum $name { $($v),* }

        impl $name {
            pub const ALL: &'static [$name] = &[$($name::$v),*];

            /// The official (upper-case) name.
            pub fn name(self) -> &'static str {
                match self { $($name::$v => $s),* }
            }

            /// Looks a name up the way `Enum[s.upper()]` does.
            pub fn parse(s: &str) -> Option<$name> {
                let up = s.to_uppercase();
                match up.as_str() { $($s => Some($name::$v),)* _ => None }
            }

            /// The bit of this value in a set bitmask.
            pub fn bit(self) -> u32 {
                1 << (self as u32)
            }
        }

        impl Serialize for $name {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(self.name())
            }
        }
    };
}

named_enum!(
    /// Object states (`environment.py:State`).
    St {
        Closed = "CLOSED",
        Open = "OPEN",
        On = "ON",
        Off = "OFF",
        Sitting = "SITTING",
        Dirty = "DIRTY",
        Clean = "CLEAN",
        Lying = "LYING",
        PluggedIn = "PLUGGED_IN",
        PluggedOut = "PLUGGED_OUT",
    }
);

named_enum!(
    /// Relations between objects (`environment.py:Relation`).
    Rel {
        On = "ON",
        Inside = "INSIDE",
        Between = "BETWEEN",
        Close = "CLOSE",
        Facing = "FACING",
        HoldsRh = "HOLDS_RH",
        HoldsLh = "HOLDS_LH",
        Sitting = "SITTING",
    }
);

named_enum!(
    /// Object properties (`environment.py:Property`).
    Prop {
        Surfaces = "SURFACES",
        Grabbable = "GRABBABLE",
        Sittable = "SITTABLE",
        Lieable = "LIEABLE",
        Hangable = "HANGABLE",
        Drinkable = "DRINKABLE",
        Eatable = "EATABLE",
        Recipient = "RECIPIENT",
        Cuttable = "CUTTABLE",
        Pourable = "POURABLE",
        CanOpen = "CAN_OPEN",
        HasSwitch = "HAS_SWITCH",
        Readable = "READABLE",
        Lookable = "LOOKABLE",
        Containers = "CONTAINERS",
        Clothes = "CLOTHES",
        Person = "PERSON",
        BodyPart = "BODY_PART",
        CoverObject = "COVER_OBJECT",
        HasPlug = "HAS_PLUG",
        HasPaper = "HAS_PAPER",
        Movable = "MOVABLE",
        Cream = "CREAM",
    }
);

/// The states present in a bitmask, in enum order.
pub fn states_of(mask: u32) -> Vec<St> {
    St::ALL
        .iter()
        .copied()
        .filter(|s| mask & s.bit() != 0)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_case_insensitively() {
        assert_eq!(St::parse("plugged_in"), Some(St::PluggedIn));
        assert_eq!(Rel::parse("HOLDS_RH"), Some(Rel::HoldsRh));
        assert_eq!(Prop::parse("Can_Open"), Some(Prop::CanOpen));
        assert_eq!(Prop::parse("FLYING"), None);
        assert_eq!(
            states_of(St::On.bit() | St::Closed.bit()),
            vec![St::Closed, St::On]
        );
    }
}
