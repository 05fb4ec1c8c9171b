// What cpp-httplib 0.11.4 allows on this machine: its stock Server, nothing of magcal's front
// door (no guards, no log, no metrics, no store), answering one route with fixed bytes.
// tests/benchmarks/compare.sh runs it beside magcal-server and nginx serving the same bytes,
// so that the ratio to nginx splits into what the library costs and what magcal adds.
//   magcal-httplib-ceiling FILE PORT-FILE [THREADS (default 64, magcal-server's --threads)]

#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "magcal/http/httplib.h"

int main(int argc, char** argv) {
  if (argc < 3 || argc > 4) {
    std::cerr << "usage: magcal-httplib-ceiling FILE PORT-FILE [THREADS]\n";
    return 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  const std::string body = bytes.str();
  const std::size_t threads = argc > 3 ? std::stoul(argv[3]) : 64;
  httplib::Server server;
  server.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  server.set_tcp_nodelay(true);
  server.set_keep_alive_max_count(10000);
  server.Get(R"(/.*)", [&](const httplib::Request&, httplib::Response& res) {
    res.set_content(body, "application/json");
  });
  const int port = server.bind_to_any_port("127.0.0.1");
  std::ofstream(argv[2]) << port << "\n";
  return server.listen_after_bind() ? 0 : 1;
}
