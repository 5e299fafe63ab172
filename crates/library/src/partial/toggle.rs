//! A two-state mode switched by one surface.

use kirchhoff_model::Direction;

/// A mode with two values switched by one surface: crossing it upwards (`Rising`) sets one value,
/// downwards (`Falling`) the other, each transition with its name (a check valve's open/close,
/// an end stop's contact/release, a maximum's choice of input).
#[derive(Clone, Copy, Debug)]
pub struct Toggle {
    /// Mode set, and the event's name, when the surface rises through zero.
    pub rising: (i32, &'static str),
    /// Mode set, and the event's name, when it falls through zero.
    pub falling: (i32, &'static str),
}

impl Toggle {
    /// Mode 1 (`on`) above the surface, mode 0 (`off`) below.
    pub const fn on_off(on: &'static str, off: &'static str) -> Self {
        Toggle { rising: (1, on), falling: (0, off) }
    }
    /// The mode for a surface value `g`: the rising side's for `g > 0`, the other's otherwise.
    pub fn mode_of(&self, g: f64) -> i32 {
        if g > 0.0 {
            self.rising.0
        } else {
            self.falling.0
        }
    }
    /// The surface crossed in direction `dir`: switch `mode` if it is on the other side, and say
    /// what happened; `None` if the mode already agrees ([`kirchhoff_model::Component::on_surface`]).
    pub fn switch(&self, dir: Direction, mode: &mut i32) -> Option<&'static str> {
        let (from, (to, name)) = match dir {
            Direction::Rising => (self.falling.0, self.rising),
            Direction::Falling => (self.rising.0, self.falling),
        };
        (*mode == from).then(|| {
            *mode = to;
            name
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn switches_only_from_the_other_side() {
        let t = Toggle::on_off("open", "close");
        let mut mode = 0;
        assert_eq!(t.switch(Direction::Falling, &mut mode), None);
        assert_eq!((t.switch(Direction::Rising, &mut mode), mode), (Some("open"), 1));
        assert_eq!(t.switch(Direction::Rising, &mut mode), None);
        assert_eq!((t.switch(Direction::Falling, &mut mode), mode), (Some("close"), 0));
    }

    #[test]
    fn mode_of_takes_the_falling_side_at_zero() {
        let t = Toggle { rising: (0, "select u1"), falling: (1, "select u2") };
        assert_eq!((t.mode_of(1e-300), t.mode_of(0.0), t.mode_of(-1.0)), (0, 1, 1));
    }
}
