//! The costmap_2d cost values. A cell's cost is a plain `u8` so grids stay flat `Vec<u8>`; these
//! named constants are the only special values.

/// Nothing known to be there.
pub const FREE_SPACE: u8 = 0;
/// The robot's centre here would put the footprint's inscribed circle on an obstacle.
pub const INSCRIBED_INFLATED_OBSTACLE: u8 = 253;
/// An obstacle occupies the cell.
pub const LETHAL_OBSTACLE: u8 = 254;
/// Nothing is known about the cell.
pub const NO_INFORMATION: u8 = 255;

/// The value `nav_msgs/OccupancyGrid` carries for a cost, as costmap_2d's publisher scales it:
/// 0 → 0, 253 → 99, 254 → 100, 255 → −1, 1..=252 → 1..=98.
pub fn to_occupancy(cost: u8) -> i8 {
    match cost {
        FREE_SPACE => 0,
        INSCRIBED_INFLATED_OBSTACLE => 99,
        LETHAL_OBSTACLE => 100,
        NO_INFORMATION => -1,
        c => (1 + (97 * (c as u32 - 1)) / 251) as i8,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn occupancy_scaling_matches_costmap_2d_publisher() {
        assert_eq!(to_occupancy(0), 0);
        assert_eq!(to_occupancy(1), 1);
        assert_eq!(to_occupancy(252), 98);
        assert_eq!(to_occupancy(253), 99);
        assert_eq!(to_occupancy(254), 100);
        assert_eq!(to_occupancy(255), -1);
    }
}
