//! A gamepad through gilrs, with the `gamepad` feature (gilrs reads devices through libudev, whose
//! headers the build then needs: `apt-get install libudev-dev pkg-config`): the left stick steers,
//! the right trigger is the throttle and the left one the brake, analog all; Start pauses.

use nvmc_scene::sim::Controls;

/// Stick travel ignored around the centre, so a worn stick does not steer.
#[cfg_attr(not(feature = "gamepad"), allow(dead_code))]
const DEAD_ZONE: f32 = 0.1;

/// The car's controls from a pad's left stick across (−1 left … 1 right) and its triggers
/// (0 … 1). Built and tested with or without the feature; only the feature reads a pad.
#[cfg_attr(not(feature = "gamepad"), allow(dead_code))]
pub fn pad_controls(stick_x: f32, right_trigger: f32, left_trigger: f32) -> Controls {
    let live = (stick_x.abs() - DEAD_ZONE).max(0.0) / (1.0 - DEAD_ZONE);
    // Steering is positive to the left (`Controls::steer`).
    Controls { throttle: right_trigger, brake: left_trigger, steer: -stick_x.signum() * live }.clamped()
}

#[cfg(feature = "gamepad")]
pub struct Gamepad {
    gilrs: gilrs::Gilrs,
}

#[cfg(feature = "gamepad")]
impl Gamepad {
    /// None, with the reason, where no gamepad can be read (no udev, no permission).
    pub fn open() -> Result<Gamepad, String> {
        gilrs::Gilrs::new().map(|gilrs| Gamepad { gilrs }).map_err(|e| e.to_string())
    }

    /// This frame's controls from the first connected pad, if any, and whether Start was
    /// pressed since the last poll.
    pub fn poll(&mut self) -> (Option<Controls>, bool) {
        let mut start = false;
        while let Some(event) = self.gilrs.next_event() {
            start |= matches!(event.event, gilrs::EventType::ButtonPressed(gilrs::Button::Start, _));
        }
        let controls = self.gilrs.gamepads().next().map(|(_, pad)| {
            let trigger = |button| pad.button_data(button).map_or(0.0, |data| data.value());
            pad_controls(
                pad.value(gilrs::Axis::LeftStickX),
                trigger(gilrs::Button::RightTrigger2),
                trigger(gilrs::Button::LeftTrigger2),
            )
        });
        (controls, start)
    }
}

/// Without the feature there is never a pad.
#[cfg(not(feature = "gamepad"))]
pub struct Gamepad;

#[cfg(not(feature = "gamepad"))]
impl Gamepad {
    pub fn open() -> Result<Gamepad, String> {
        Err("built without the gamepad feature".into())
    }

    pub fn poll(&mut self) -> (Option<Controls>, bool) {
        (None, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stick_steers_past_its_dead_zone_and_the_triggers_drive() {
        assert_eq!(pad_controls(0.05, 0.0, 0.0).steer, 0.0, "inside the dead zone");
        assert_eq!(pad_controls(1.0, 0.0, 0.0).steer, -1.0, "full right");
        assert_eq!(pad_controls(-1.0, 0.0, 0.0).steer, 1.0, "full left");
        assert!((pad_controls(-0.55, 0.0, 0.0).steer - 0.5).abs() < 1e-6, "half-way past the dead zone");
        let pedals = pad_controls(0.0, 0.75, 0.25);
        assert_eq!((pedals.throttle, pedals.brake), (0.75, 0.25));
        assert_eq!(pad_controls(f32::NAN, 2.0, -1.0), Controls { throttle: 1.0, brake: 0.0, steer: 0.0 });
    }
}
