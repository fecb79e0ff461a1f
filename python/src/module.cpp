// obstab._obstab: the configuration (obstab.Config), the error mapping, the core helpers and the
// submodules pmsm, im, sim, tune, testing (python/obstab/*.py re-export them with docs).
#include <pybind11/stl.h>

#include <memory>

#include "bindings.hpp"
#include "cli.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/core/margins.hpp"
#include "obstab/error.hpp"
#include "obstab/im/config.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/version.hpp"
#include "reproduce.hpp"

namespace obstab::python {

const io::Schema& schema() {
  // Every command registered on a Cli: the same keys, rules, checks and advisories as the program.
  static const std::unique_ptr<cli::Cli> program = [] {
    auto c = std::make_unique<cli::Cli>();
    cli::register_all_commands(*c);
    c->schema().set_vocabulary(
        io::Vocabulary{"set", "explain", "obstab.Config.keys()", "obstab.Config.explain(KEY)"});
    return c;
  }();
  return program->schema();
}

const io::Config& validated(const io::Config& config) {
  config.validate();
  return config;
}

namespace {

template <class T, class Owner>
py::array_t<T> owned_array(std::unique_ptr<Owner> owner, const T* data, std::vector<py::ssize_t> shape,
                           std::vector<py::ssize_t> strides) {
  Owner* raw = owner.release();
  py::capsule free_when_done(raw, [](void* p) { delete static_cast<Owner*>(p); });
  return py::array_t<T>(std::move(shape), std::move(strides), data, free_when_done);
}

}  // namespace

py::array_t<double> to_array(std::vector<double>&& values) {
  auto owner = std::make_unique<std::vector<double>>(std::move(values));
  const auto n = static_cast<py::ssize_t>(owner->size());
  const double* data = owner->data();
  return owned_array(std::move(owner), data, {n}, {static_cast<py::ssize_t>(sizeof(double))});
}

py::array_t<std::int64_t> to_int_array(std::vector<std::int64_t>&& values) {
  auto owner = std::make_unique<std::vector<std::int64_t>>(std::move(values));
  const auto n = static_cast<py::ssize_t>(owner->size());
  const std::int64_t* data = owner->data();
  return owned_array(std::move(owner), data, {n}, {static_cast<py::ssize_t>(sizeof(std::int64_t))});
}

py::array_t<std::complex<double>> to_array(Eigen::MatrixXcd&& values) {
  auto owner = std::make_unique<Eigen::MatrixXcd>(std::move(values));
  const auto rows = static_cast<py::ssize_t>(owner->rows()), cols = static_cast<py::ssize_t>(owner->cols());
  const std::complex<double>* data = owner->data();
  const auto item = static_cast<py::ssize_t>(sizeof(std::complex<double>));
  return owned_array(std::move(owner), data, {rows, cols}, {item, item * rows});
}

py::array_t<double> to_array(Eigen::MatrixXd&& values) {
  auto owner = std::make_unique<Eigen::MatrixXd>(std::move(values));
  const auto rows = static_cast<py::ssize_t>(owner->rows()), cols = static_cast<py::ssize_t>(owner->cols());
  const double* data = owner->data();
  const auto item = static_cast<py::ssize_t>(sizeof(double));
  return owned_array(std::move(owner), data, {rows, cols}, {item, item * rows});
}

py::array_t<std::complex<double>> to_array(const Eigen::VectorXcd& values) {
  return to_array(Eigen::MatrixXcd(values)).reshape({values.size()});
}

py::array_t<std::complex<double>> to_array(const std::vector<std::complex<double>>& values) {
  py::array_t<std::complex<double>> a(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), a.mutable_data());
  return a;
}

std::vector<double> to_vector(const py::array_t<double, py::array::c_style | py::array::forcecast>& a) {
  if (a.ndim() != 1)
    throw InputError("array: must be one-dimensional (has " + std::to_string(a.ndim()) + ")");
  return std::vector<double>(a.data(), a.data() + a.size());
}

namespace {

// Python value -> the text Config::set parses: floats by repr (the shortest text that reads back
// to the same double), booleans as true/false, integers and strings as they are.
std::string value_text(const py::handle& value) {
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::float_>(value)) return py::repr(value).cast<std::string>();
  if (py::isinstance<py::int_>(value)) return py::str(value).cast<std::string>();
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  throw InputError("set: value " + py::repr(value).cast<std::string>() +
                   ": must be a float, int, bool or str");
}

py::object get_value(const io::Config& c, const std::string& key) {
  const io::KeySpec* spec = c.schema().find(key);
  if (spec == nullptr) c.explain(key);  // throws InputError "unknown key ... (did you mean ...)"
  if (spec == nullptr || !c.has(key)) return py::none();
  switch (spec->type) {
    case io::ValueType::real:
      return py::float_(c.get_double(key));
    case io::ValueType::integer:
      return py::int_(c.get_int(key));
    case io::ValueType::boolean:
      return py::bool_(c.get_bool(key));
    default:
      return py::str(c.get_string(key));
  }
}

void bind_config(py::module_& m) {
  py::class_<io::Config>(m, "Config",
                         "The effective configuration of obstab: the embedded defaults (the papers' "
                         "motors), a TOML file and one-key overrides, with the obstab program's keys, "
                         "rules and messages. SI units unless the key ends in _pu, _rpm, _deg, _hz, _db.")
      .def(py::init([] { return io::Config(schema()); }), "The embedded defaults.")
      .def_static(
          "defaults", [] { return io::Config(schema()); }, "The embedded defaults (the papers' motors).")
      .def_static(
          "from_toml",
          [](const std::string& path) {
            io::Config c(schema());
            c.merge_file(path);
            c.validate();
            return c;
          },
          py::arg("path"), "The defaults merged with a TOML file (the obstab program's --config FILE).")
      .def_static(
          "from_toml_string",
          [](const std::string& text, const std::string& source) {
            io::Config c(schema());
            c.merge_toml(text, source);
            c.validate();
            return c;
          },
          py::arg("text"), py::arg("source") = "<string>", "The defaults merged with TOML text.")
      .def(
          "set",
          [](io::Config& c, const std::string& key, const py::handle& value) -> io::Config& {
            c.set(key, value_text(value));
            return c;
          },
          py::arg("key"), py::arg("value"), py::return_value_policy::reference_internal,
          "Sets one key (the program's --set KEY=VALUE) and returns the configuration, so that calls "
          "chain: Config.defaults().set('pmsm.R_s', 4.0). Raises obstab.InputError naming key, value "
          "and rule.")
      .def("get", &get_value, py::arg("key"),
           "The value of a key (float, int, bool or str; None when unset).")
      .def("__getitem__", &get_value, py::arg("key"))
      .def("validate", &io::Config::validate, "Runs the cross-key checks (InputError on the first failure).")
      .def("warnings", &io::Config::advisories, "The advisories (one line each) about accepted values.")
      .def("origin", &io::Config::origin, py::arg("key"), "'default', 'derived', 'FILE:LINE' or 'set'.")
      .def("explain", &io::Config::explain, py::arg("key"), "Value, unit, origin and rule of a key.")
      .def("source", &io::Config::source, "The sources in one line, e.g. 'embedded defaults + 2 set'.")
      .def("to_toml", &io::Config::to_toml, "The effective configuration as TOML.")
      .def(
          "copy", [](const io::Config& c) { return io::Config(c); }, "An independent copy.")
      .def("__copy__", [](const io::Config& c) { return io::Config(c); })
      .def("__deepcopy__", [](const io::Config& c, const py::dict&) { return io::Config(c); })
      .def_static(
          "keys",
          [] {
            std::vector<std::string> keys;
            for (const io::KeySpec& k : schema().keys()) keys.push_back(k.key);
            return keys;
          },
          "Every configuration key.")
      .def_static(
          "unit",
          [](const std::string& key) {
            const io::KeySpec* spec = schema().find(key);
            if (spec == nullptr) io::Config(schema()).explain(key);  // InputError: unknown key
            return spec == nullptr ? std::string() : spec->unit;
          },
          py::arg("key"), "The unit of a key ('' when dimensionless).")
      .def("__repr__", [](const io::Config& c) { return "<obstab.Config: " + c.source() + ">"; });
}

// core: frequency grids, frequency response and margins of a state space.
void bind_core(py::module_& m) {
  m.def(
      "linspace", [](double lo, double hi, int n) { return to_array(core::linspace(lo, hi, n)); },
      py::arg("lo"), py::arg("hi"), py::arg("n"), "n evenly spaced points lo..hi (numpy.linspace's points).");
  m.def(
      "logspace", [](double lo, double hi, int n) { return to_array(core::logspace(lo, hi, n)); },
      py::arg("lo"), py::arg("hi"), py::arg("n"), "n log-spaced frequencies lo..hi (rad/s), both > 0.");
  py::class_<core::RealStateSpace>(m, "StateSpace",
                                   "A real state space x' = A x + B u, y = C x + D u (SI units, 1/s).")
      .def_property_readonly("A",
                             [](const core::RealStateSpace& s) { return to_array(Eigen::MatrixXd(s.A)); })
      .def_property_readonly("B",
                             [](const core::RealStateSpace& s) { return to_array(Eigen::MatrixXd(s.B)); })
      .def_property_readonly("C",
                             [](const core::RealStateSpace& s) { return to_array(Eigen::MatrixXd(s.C)); })
      .def_property_readonly("D",
                             [](const core::RealStateSpace& s) { return to_array(Eigen::MatrixXd(s.D)); })
      .def_readonly("state_names", &core::RealStateSpace::state_names)
      .def_readonly("input_names", &core::RealStateSpace::input_names)
      .def_readonly("output_names", &core::RealStateSpace::output_names)
      .def(
          "frequency_response",
          [](const core::RealStateSpace& s,
             const py::array_t<double, py::array::c_style | py::array::forcecast>& w, int input, int output) {
            const std::vector<double> grid = to_vector(w);
            core::FrequencyResponse fr;
            {
              py::gil_scoped_release release;
              fr = core::frequency_response(s, grid, input, output);
            }
            return to_array(fr.value);
          },
          py::arg("w"), py::arg("input") = 0, py::arg("output") = 0,
          "G(j w) of one channel at the frequencies w (rad/s), a complex array.");
}

void translate_errors() {
  // obstab::InputError (bad input: the program's exit 2) -> obstab.InputError(ValueError) with
  // key, value and rule; other std::runtime_error (a computation failed: exit 1) ->
  // obstab.ComputationError(RuntimeError).
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const FieldError& e) {
      py::object cls = py::module_::import("obstab._errors").attr("InputError");
      py::object err = cls(e.what(), e.field(), e.value(), e.rule());
      PyErr_SetObject(cls.ptr(), err.ptr());
    } catch (const InputError& e) {
      py::object cls = py::module_::import("obstab._errors").attr("InputError");
      py::object err = cls(e.what());
      PyErr_SetObject(cls.ptr(), err.ptr());
    } catch (const std::logic_error&) {
      throw;  // a programming error: RuntimeError by pybind11's default translation
    } catch (const std::runtime_error& e) {
      py::object cls = py::module_::import("obstab._errors").attr("ComputationError");
      PyErr_SetObject(cls.ptr(), cls(e.what()).ptr());
    }
  });
}

}  // namespace
}  // namespace obstab::python

PYBIND11_MODULE(_obstab, m) {
  namespace py = pybind11;
  using namespace obstab::python;
  m.doc() = "obstab: small-signal stability analysis of sensorless motor-drive observers (compiled part)";
  m.attr("__version__") = OBSTAB_VERSION;
  translate_errors();
  bind_config(m);
  py::module_ core = m.def_submodule("core", "state spaces, grids");
  bind_core(core);
  py::module_ pmsm = m.def_submodule("pmsm", "PMSM adaptive observer (paper 001)");
  bind_pmsm(pmsm);
  py::module_ im = m.def_submodule("im", "induction-motor speed-adaptive observer (paper 002)");
  bind_im(im);
  py::module_ sim = m.def_submodule("sim", "time-domain simulation");
  bind_sim(sim);
  py::module_ tune = m.def_submodule("tune", "observer tuning");
  bind_tune(tune);
  py::module_ testing = m.def_submodule("testing", "stability requirements");
  bind_testing_pmsm(testing);
  bind_testing_im(testing);
}
