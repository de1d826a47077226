//! The hitch + controller FMU: the generic FMI 2.0 layer exported for [`Hitch`].
use powered_trailer::models::hitch::Hitch;
powered_trailer::export_fmi2!(Hitch);
