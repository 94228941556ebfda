// MuJoCo's bare mj_step on the same bundled URDF arms, for a side-by-side with BM_PlantStep
// (built only when Debian's libmujoco-dev is installed). Like the Bullet plant: no contact, no
// joint limits (mjDSBL_CONSTRAINT), gravity (0, 0, −9.81), semi-implicit Euler, the same dt and
// a constant 0.5 N·m on every joint from the preset's q0.

#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include <cstring>
#include <memory>
#include <string>

#include "scenes/model_catalogue.h"
#include "scenes/presets.h"

namespace armbench::scenes {
namespace {

void BM_MuJoCoStep(benchmark::State& state, const char* preset_name) {
  auto preset = FindPreset(preset_name);
  const BundledModel* model =
      preset.ok() ? FindBundledModel(preset->scene.arm.model) : nullptr;
  if (model == nullptr) {
    state.SkipWithError("no bundled model for the preset");
    return;
  }
  // The URDF from memory through MuJoCo's virtual file system (mjVFS is large: on the heap).
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const std::string file = std::string(model->name) + ".urdf";
  const int size = static_cast<int>(model->urdf.size());
  if (mj_makeEmptyFileVFS(vfs.get(), file.c_str(), size) != 0) {
    state.SkipWithError("mj_makeEmptyFileVFS failed");
    return;
  }
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), file.c_str())], model->urdf.data(),
              model->urdf.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML(file.c_str(), vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (m == nullptr) {
    state.SkipWithError(error);
    return;
  }
  m->opt.timestep = preset->options.dt;
  m->opt.integrator = mjINT_EULER;
  m->opt.disableflags |= mjDSBL_CONSTRAINT | mjDSBL_CONTACT;
  m->opt.gravity[0] = 0.0;
  m->opt.gravity[1] = 0.0;
  m->opt.gravity[2] = -9.81;
  mjData* d = mj_makeData(m);
  for (int i = 0; i < m->nq && i < preset->scene.q0.size(); ++i) d->qpos[i] = preset->scene.q0[i];
  for (int i = 0; i < m->nv; ++i) d->qfrc_applied[i] = 0.5;
  for (auto _ : state) {
    mj_step(m, d);
    benchmark::DoNotOptimize(d->qpos);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["dof"] = m->nv;
  mj_deleteData(d);
  mj_deleteModel(m);
}
BENCHMARK_CAPTURE(BM_MuJoCoStep, ur5-faults, "ur5-faults");
BENCHMARK_CAPTURE(BM_MuJoCoStep, panda7-faults, "panda7-faults");

}  // namespace
}  // namespace armbench::scenes
