//! Gaits and contact schedules, with switching at any time.
