#include "common/learning/q_functional.h"

namespace rqf {

std::string QFunctionalSpec::Validate() const {
  if (std::string e = basis.Validate(); !e.empty()) return e;
  return network_spec().Validate();
}

template <typename Scalar>
QFunctional<Scalar>::QFunctional(const QFunctionalSpec& spec)
    : spec_(spec), basis_(spec.basis), network_(spec.network_spec()) {}

template <typename Scalar>
void QFunctional<Scalar>::Coefficients(const MatrixRef<Scalar>& observations, MlpWorkspace<Scalar>* ws) const {
  network_.Forward(observations, ws);
}

template <typename Scalar>
void QFunctional<Scalar>::Values(const MatrixRef<Scalar>& observations, const MatrixRef<Scalar>& actions,
                                 MlpWorkspace<Scalar>* ws, Matrix<Scalar>* phi, Vector<Scalar>* q) const {
  network_.Forward(observations, ws);
  basis_.Evaluate(actions, phi);
  *q = ws->output().cwiseProduct(*phi).colwise().sum().transpose();
}

template <typename Scalar>
void QFunctional<Scalar>::CandidateValues(const MatrixRef<Scalar>& coefficients,
                                          const MatrixRef<Scalar>& candidates_phi, Matrix<Scalar>* q) {
  q->resize(candidates_phi.cols(), coefficients.cols());
  q->noalias() = candidates_phi.transpose() * coefficients;
}

template class QFunctional<float>;
template class QFunctional<double>;

}  // namespace rqf
