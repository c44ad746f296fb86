#include "kairos/dds/wait.hpp"

#include <future>
#include <memory>
#include <thread>

namespace kairos::dds {

bool finished_within(std::chrono::milliseconds budget, std::function<void()> work) {
  // The promise is shared: a thread that outlives the wait still has it.
  auto done = std::make_shared<std::promise<void>>();
  auto finished = done->get_future();
  std::thread([done, work = std::move(work)] {
    try {
      work();
      done->set_value();
    } catch (...) {
      done->set_exception(std::current_exception());
    }
  }).detach();
  if (finished.wait_for(budget) != std::future_status::ready) return false;
  finished.get();  // what `work` threw, if it threw
  return true;
}

}  // namespace kairos::dds
