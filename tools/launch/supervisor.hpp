#pragma once
// The launcher's processes: spawn, watch, signal, restart (kairos-launch).
// A child dies with the launcher (PR_SET_PDEATHSIG), ignores SIGINT (the
// launcher forwards a clean stop) and writes stdout and stderr to its log.
#include <sys/types.h>

#include <chrono>
#include <string>
#include <vector>

namespace kairos::tools {

class NetnsFabric;

/// The log of process `name` in `log_dir`: <name>.log, or <name>.restart-<n>.log
/// for its n-th restart (the Supervisor writes them; the summary reads them).
std::string log_file(const std::string& log_dir, const std::string& name, int restart);

struct Child {
  std::string name;               ///< kairos-plant, kairos-agent-2, fast-discovery-server, ...
  std::vector<std::string> argv;  ///< argv[0] is the executable's path
  pid_t pid = -1;
  bool running = false;
  int status = 0;               ///< waitpid status
  bool expected_death = false;  ///< killed by a scheduled fault; not a failure
  bool service = false;         ///< not part of the run: its end is no failure (the Discovery Server, the recorder)
  bool ends_after_run = false;  ///< a service that ends by itself once the run's processes are gone (the recorder)
  std::string ready_marker{};   ///< a service: the next process starts once its log shows this (up to 5 s)
  /// A service the run's start waits for (the gated recorder: the plant
  /// awaits its clock reader): its end before step 0 is the run's failure.
  bool gates_start = false;
  int host = -2;                ///< namespace mode: the host namespace (-1: the switch), -2: none
  int restarts = 0;

  /// "running", "exit 4", "killed by signal 9 (Killed)".
  std::string describe() const;
  bool succeeded() const;
  /// Ended badly and not by the launcher's own doing.
  bool failed() const;
  /// Exited with the processes' peer-timeout code (kairos/dds/process.hpp).
  bool timed_out() const;
};

class Supervisor {
 public:
  /// `log_dir`: one log per process; `fabric`: namespace mode, else null.
  Supervisor(std::vector<Child> children, std::string log_dir, const NetnsFabric* fabric);
  ~Supervisor();  ///< SIGKILLs whatever still runs
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  /// Starts every child, `spacing` apart (a service gets 300 ms to listen,
  /// or until its log shows its `ready_marker`, up to 5 s).
  void spawn_all(std::chrono::milliseconds spacing);
  /// Starts a dead child again (an agent with --resume), logging to a new file.
  void restart(Child& c);
  /// Collects the children that ended (non-blocking).
  void reap();
  /// Signals every child, waits up to `grace`, then SIGKILLs the rest.
  void stop_all(int sig, std::chrono::milliseconds grace);
  /// Waits up to `grace` for the services that end by themselves after the
  /// run (ends_after_run), then SIGTERMs them and gives them 3 s more.
  void let_services_end(std::chrono::milliseconds grace);
  /// SIGKILLs one child and waits until it is gone.
  void kill_now(Child& c);
  /// A startup that failed: every child forgotten (logs kept as <name>.attempt-<n>.log).
  void reset_for_attempt(int attempt);

  bool any_running() const;  ///< a child that is not a service
  bool any_alive() const;
  Child* find(const std::string& name);
  std::vector<Child>& children() { return children_; }
  const std::vector<Child>& children() const { return children_; }
  std::string log_path(const Child& c) const;

 private:
  void spawn(Child& c, const std::string& log);
  void signal_all(int sig);

  std::vector<Child> children_;
  std::string log_dir_;
  const NetnsFabric* fabric_;
};

/// The last `lines` lines of a log, each prefixed "  | " (a failure's cause on
/// the terminal, not only on disk).
std::string log_tail(const std::string& path, std::size_t lines);

/// The text after `marker` on the last line of a log that has it ("" if none).
std::string last_marked(const std::string& path, const std::string& marker);

}  // namespace kairos::tools
