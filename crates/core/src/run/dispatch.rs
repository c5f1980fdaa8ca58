//! Running code generic over a robot's joint count `N` for the count a
//! scenario's robot has.

/// Calls `$f::<N>($args)` with `N` the robot's joint count, one
/// monomorphised loop per supported count (2 to 7): the hot loop works on
/// fixed-size arrays and never allocates, whatever the robot.
macro_rules! with_joints {
    ($n:expr, $f:ident ( $($arg:expr),* $(,)? )) => {
        match $n {
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            n => Err(RunError::Joints(n)),
        }
    };
}

pub(crate) use with_joints;
