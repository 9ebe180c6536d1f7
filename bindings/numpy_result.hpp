// Results as fresh NumPy arrays, made by numpy.empty and filled through the
// buffer protocol: nanobind's Eigen return (an ndarray wrapper passed through
// numpy.asarray) was most of a call to rnea on the ALEX tree (docs/multibody.md).
#pragma once

#include <Eigen/Core>
#include <nanobind/nanobind.h>

namespace bindings {

// A fresh float64 array of this shape, filled by fill(double* c_order_data).
template <class Fill>
nanobind::object numpy_array(nanobind::object shape, Fill fill) {
  // Leaked on purpose: it must outlive every module at interpreter exit.
  static PyObject* empty = nanobind::object(nanobind::module_::import_("numpy").attr("empty")).release().ptr();
  PyObject* args[] = {shape.ptr()};
  nanobind::object out = nanobind::steal(PyObject_Vectorcall(empty, args, 1, nullptr));
  Py_buffer view;
  if (!out.is_valid() || PyObject_GetBuffer(out.ptr(), &view, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE) != 0)
    throw nanobind::python_error();
  fill(static_cast<double*>(view.buf));
  PyBuffer_Release(&view);
  return out;
}

// Any Eigen vector as a 1-D array.
inline nanobind::object numpy_vector(const Eigen::Ref<const Eigen::VectorXd>& x) {
  return numpy_array(nanobind::int_(x.size()), [&](double* out) {
    Eigen::Map<Eigen::VectorXd>(out, x.size()) = x;
  });
}

// Any Eigen matrix as a 2-D array (C order).
inline nanobind::object numpy_matrix(const Eigen::Ref<const Eigen::MatrixXd>& X) {
  return numpy_array(nanobind::make_tuple(X.rows(), X.cols()), [&](double* out) {
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(out, X.rows(), X.cols()) = X;
  });
}

}  // namespace bindings
