#pragma once
// Shared pieces of the extension module obstab._obstab (python/src/*.cpp): the configuration
// schema of the obstab program, numpy arrays that take over computed buffers, and the readers of
// the analysis setups from a configuration with the options of the CLI commands as keywords.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <complex>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "obstab/im/closed_loop.hpp"
#include "obstab/io/config.hpp"
#include "obstab/pmsm/linear_models.hpp"

namespace obstab::python {

namespace py = pybind11;

// The schema of every key the obstab program knows (its commands' registrations), with the
// Python names of the configuration's operations in the messages ("set: pmsm.L_d = ...").
const io::Schema& schema();

// A configuration validated as a command sees it (Config::load validates after the overrides).
const io::Config& validated(const io::Config& config);

// A 1-D numpy array owning `values` (moved, not copied).
py::array_t<double> to_array(std::vector<double>&& values);
py::array_t<std::int64_t> to_int_array(std::vector<std::int64_t>&& values);
// A 2-D numpy array (rows x cols, Fortran order) owning an Eigen matrix (moved).
py::array_t<std::complex<double>> to_array(Eigen::MatrixXcd&& values);
py::array_t<double> to_array(Eigen::MatrixXd&& values);
py::array_t<std::complex<double>> to_array(const Eigen::VectorXcd& values);
py::array_t<std::complex<double>> to_array(const std::vector<std::complex<double>>& values);
// A copy of a 1-D numpy array (any float dtype) as doubles.
std::vector<double> to_vector(const py::array_t<double, py::array::c_style | py::array::forcecast>& a);

// The CLI's analysis setup of the PMSM commands: motor and tuning from the configuration, the
// MTPA point (current p.u. >= 0, torque_sign) and the loop ("flux" or "resistance"); InputError
// naming the keyword ("current = -1: must be >= 0 (p.u.)").
pmsm::AnalysisSetup pmsm_setup(const io::Config& config, const std::string& loop, double current,
                               int torque_sign);
// The IM setup of the CLI commands: motor, observer, speed PI and rotor flux.
im::AnalysisSetup im_setup(const io::Config& config);

void bind_pmsm(py::module_& m);
void bind_im(py::module_& m);
void bind_sim(py::module_& m);
void bind_tune(py::module_& m);
void bind_testing_pmsm(py::module_& m);
void bind_testing_im(py::module_& m);

}  // namespace obstab::python
