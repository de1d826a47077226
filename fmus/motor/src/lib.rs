//! The drive-motor FMU: the generic FMI 2.0 layer exported for [`Motor`].
use powered_trailer::models::motor::Motor;
powered_trailer::export_fmi2!(Motor);
