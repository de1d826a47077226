//! The car FMU: the generic FMI 2.0 layer exported for [`Car`].
use powered_trailer::models::car::Car;
powered_trailer::export_fmi2!(Car);
