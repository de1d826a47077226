//! The trailer FMU: the generic FMI 2.0 layer exported for [`Trailer`].
use powered_trailer::models::trailer::Trailer;
powered_trailer::export_fmi2!(Trailer);
