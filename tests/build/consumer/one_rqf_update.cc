// One RQF update of a 4-agent team of the paper's Q-functionals (42 -> 64 -> 6 here, to stay quick) on a random
// joint batch, through the installed rqf::core. Prints the loss before and after 20 updates on the same batch;
// exits 1 unless both are finite and the loss fell.
#include <cmath>
#include <cstdio>

#include "common/learning/relational_graph.h"
#include "common/learning/td_update.h"

int main() {
  rqf::QFunctionalSpec spec;
  spec.hidden_sizes = {64};
  auto team = rqf::MakeTeam<float>(4, spec, rqf::AdamOptions{}, rqf::Rng(1));
  rqf::JointBatch<float> batch;
  batch.Resize(4, spec.observation_dim, 2, 64);
  rqf::Rng rng(2);
  for (int j = 0; j < 4; ++j) {
    for (auto* m : {&batch.observations[j], &batch.next_observations[j], &batch.actions[j]}) {
      for (Eigen::Index i = 0; i < m->size(); ++i) m->data()[i] = float(rng.Uniform(-1, 1));
    }
  }
  for (int b = 0; b < 64; ++b) batch.rewards[b] = float(rng.Uniform(-1, 1));
  rqf::UpdateOptions options;
  options.loss.kind = rqf::TdLoss::kHuber;
  rqf::TdUpdater<float> updater(options, nullptr);
  const rqf::RelationalGraph graph = rqf::RelationalGraph::PaperBefore(4);
  const double first = updater.RelationalUpdate(team, batch, graph, rng).loss;
  double last = first;
  for (int i = 0; i < 20; ++i) last = updater.RelationalUpdate(team, batch, graph, rng).loss;
  std::printf("loss %.6g -> %.6g\n", first, last);
  return std::isfinite(first) && std::isfinite(last) && last < first ? 0 : 1;
}
