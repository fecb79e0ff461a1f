// Configuration keys sim.im.* of the IM drive and the reader of ImDriveOptions (with the im.* keys
// of the im module for the motor, the observer gains, the speed adaptation and the rotor flux).
#include "im_drive_fields.hpp"
#include "obstab/im/config.hpp"
#include "obstab/sim/im_drive.hpp"

namespace obstab::sim {

void register_im_drive_config(io::Schema& schema) {
  // The motor, the observer gains, the speed adaptation and the rotor flux are the im module's
  // keys (im.*, read by im::read_motor and friends). The obstab CLI registers them through the
  // im module first; a library user who builds a schema with the drive's keys only gets them here,
  // so that read_im_drive_options never falls back to built-in defaults.
  if (schema.find("im.R_s") == nullptr) im::register_config(schema);
  // The drive's keys, from their field list (src/sim/im_drive_fields.hpp).
  io::fields::add_fields(schema, detail::im_drive_fields());
  schema.set_default_source("sim.im", "paper 002 Section IV");
  schema.set_default_source("sim.im.J", "assumed: not in paper 002");
  schema.set_default_source("sim.im.B", "obstab choice");
  schema.set_default_source("sim.im.plant_substeps", "obstab choice");
  schema.set_default_source("sim.im.record_every", "obstab choice");
  schema.set_default_source("sim.im.torque_max_pu", "obstab choice");
  for (const char* k : {"sim.im.J", "sim.im.speed_bandwidth_hz", "sim.im.current_bandwidth_hz"})
    schema.mark_paper_value("im", k);
}

ImDriveOptions read_im_drive_options(const io::Config& c) {
  ImDriveOptions o;
  // im.* keys: one reader per struct, written once in the im module (src/im/config.cpp).
  o.plant = im::read_motor(c);
  o.observer_model = o.plant;  // same parameters; the observer keeps its own copy
  o.observer = im::read_observer(c);
  o.speed = im::read_speed_loop(c);
  o.control.rotor_flux_ref = im::read_rotor_flux(c);
  io::fields::read_fields(c, detail::im_drive_fields(), o);
  throw_if_invalid(o.validate());
  return o;
}

}  // namespace obstab::sim
