// stream-copy: MPI memory-bandwidth benchmark in the spirit of McCalpin's STREAM "copy" kernel.
//
// Usage:
//   mpirun -np N stream-copy [--mib-per-rank M] [--repeats R] [--kernel loop|memcpy] [--json FILE]
//
//   --mib-per-rank M  size of EACH of the two arrays (source a, destination c) on every rank, in MiB
//                     (default 512; must be far larger than the last-level cache)
//   --repeats R       number of timed repeats (default 20); one untimed warm-up copy precedes them
//   --kernel K        "loop" (default): plain load/store loop, kept from becoming a memcpy call;
//                     "memcpy": the C library's memcpy (may use non-temporal stores)
//   --json FILE       rank 0 writes the result as a JSON object to FILE
//
// Every rank allocates its own 64-byte aligned arrays of doubles and first-touches them itself
// (one thread per rank, no OpenMP), then runs c[i] = a[i].  Before each timed repeat all ranks
// meet in MPI_Barrier; the time of a repeat is the maximum over the ranks.  Bandwidth counts the
// STREAM convention of 16 B per element (8 B read + 8 B written; write-allocate traffic is not
// counted), summed over all ranks:  GB/s = 16 * elements_per_rank * ranks / time / 1e9.
// After the repeats every rank verifies c == a, so the copy cannot be elided.

// C API only: keeps the deprecated MPI C++ bindings (and their warnings) out.
#ifndef OMPI_SKIP_MPICXX
#define OMPI_SKIP_MPICXX 1
#endif
#ifndef MPICH_SKIP_MPICXX
#define MPICH_SKIP_MPICXX 1
#endif
#include <mpi.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace {

constexpr std::size_t kAlign = 64;
constexpr double kBytesPerElement = 2.0 * sizeof(double);

enum class Kernel { kLoop, kMemcpy };

struct Options {
  double mib_per_rank = 512.0;
  int repeats = 20;
  Kernel kernel = Kernel::kLoop;
  std::string json_path;
};

struct FreeDeleter {
  void operator()(double* p) const { std::free(p); }
};
using Buffer = std::unique_ptr<double[], FreeDeleter>;

// Pointers stored here escape to the outside world, so the compiler must assume that the opaque
// MPI calls between repeats may read the arrays: no repeat can be merged away or dropped.
double* volatile g_escape_a = nullptr;
double* volatile g_escape_c = nullptr;

void print_usage(std::FILE* out) {
  std::fprintf(out,
               "usage: stream-copy [--mib-per-rank M (default 512)] [--repeats R (default 20)]"
               " [--kernel loop|memcpy (default loop)] [--json FILE]\n");
}

// Returns 0 on success, 1 for --help, 2 on a usage error (message printed by rank 0 only).
int parse_args(int argc, char** argv, Options& opt, bool verbose) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        if (verbose) std::fprintf(stderr, "stream-copy: %s needs a value\n", name);
        return nullptr;
      }
      return argv[++i];
    };
    if (arg == "-h" || arg == "--help") {
      if (verbose) print_usage(stdout);
      return 1;
    } else if (arg == "--mib-per-rank") {
      const char* v = value("--mib-per-rank");
      if (!v) return 2;
      char* end = nullptr;
      opt.mib_per_rank = std::strtod(v, &end);
      if (*end != '\0' || !(opt.mib_per_rank > 0.0)) {
        if (verbose) std::fprintf(stderr, "stream-copy: bad --mib-per-rank '%s'\n", v);
        return 2;
      }
    } else if (arg == "--repeats") {
      const char* v = value("--repeats");
      if (!v) return 2;
      char* end = nullptr;
      const long r = std::strtol(v, &end, 10);
      if (*end != '\0' || r < 1 || r > 1000000) {
        if (verbose) std::fprintf(stderr, "stream-copy: bad --repeats '%s'\n", v);
        return 2;
      }
      opt.repeats = static_cast<int>(r);
    } else if (arg == "--kernel") {
      const char* v = value("--kernel");
      if (!v) return 2;
      if (std::strcmp(v, "loop") == 0) {
        opt.kernel = Kernel::kLoop;
      } else if (std::strcmp(v, "memcpy") == 0) {
        opt.kernel = Kernel::kMemcpy;
      } else {
        if (verbose) std::fprintf(stderr, "stream-copy: bad --kernel '%s' (loop or memcpy)\n", v);
        return 2;
      }
    } else if (arg == "--json") {
      const char* v = value("--json");
      if (!v) return 2;
      opt.json_path = v;
    } else {
      if (verbose) {
        std::fprintf(stderr, "stream-copy: unknown argument '%s'\n", arg.c_str());
        print_usage(stderr);
      }
      return 2;
    }
  }
  return 0;
}

Buffer allocate(std::size_t n) {
  std::size_t bytes = n * sizeof(double);
  bytes = (bytes + kAlign - 1) / kAlign * kAlign;  // aligned_alloc wants a multiple of the alignment
  return Buffer(static_cast<double*>(std::aligned_alloc(kAlign, bytes)));
}

// Compilers turn a plain copy loop into a call to memcpy, whose large-size path (non-temporal stores,
// rep movsb, ...) depends on the C library.  The default kernel stays an ordinary load/store loop,
// like the streaming loops of the solver; --kernel memcpy measures the library routine instead.
#if defined(__clang__)
#define STREAM_COPY_NO_MEMCPY __attribute__((no_builtin("memcpy")))
#elif defined(__GNUC__)
#define STREAM_COPY_NO_MEMCPY __attribute__((optimize("no-tree-loop-distribute-patterns")))
#else
#define STREAM_COPY_NO_MEMCPY
#endif

// The kernels.  Kept out of line so that every repeat runs the same code.
[[gnu::noinline]] STREAM_COPY_NO_MEMCPY void copy_loop(const double* __restrict a, double* __restrict c,
                                                       std::size_t n) {
  const double* __restrict src = std::assume_aligned<kAlign>(a);
  double* __restrict dst = std::assume_aligned<kAlign>(c);
  for (std::size_t i = 0; i < n; ++i) dst[i] = src[i];
}

[[gnu::noinline]] void copy_memcpy(const double* a, double* c, std::size_t n) {
  std::memcpy(c, a, n * sizeof(double));
}

void copy(Kernel kernel, const double* a, double* c, std::size_t n) {
  if (kernel == Kernel::kMemcpy)
    copy_memcpy(a, c, n);
  else
    copy_loop(a, c, n);
}

int count_nodes(MPI_Comm comm) {
  MPI_Comm node_comm;
  MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node_comm);
  int node_rank = 0;
  MPI_Comm_rank(node_comm, &node_rank);
  MPI_Comm_free(&node_comm);
  int leader = node_rank == 0 ? 1 : 0;
  int nodes = 0;
  MPI_Allreduce(&leader, &nodes, 1, MPI_INT, MPI_SUM, comm);
  return nodes;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

int run(const Options& opt, MPI_Comm comm) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  const int nodes = count_nodes(comm);

  const auto n = static_cast<std::size_t>(opt.mib_per_rank * 1024.0 * 1024.0 / sizeof(double));
  if (n == 0) {
    if (rank == 0) std::fprintf(stderr, "stream-copy: array size rounds to zero elements\n");
    return 2;
  }
  const std::size_t bytes_per_array = n * sizeof(double);

  Buffer a = allocate(n);
  Buffer c = allocate(n);
  int ok = (a && c) ? 1 : 0;
  int all_ok = 0;
  MPI_Allreduce(&ok, &all_ok, 1, MPI_INT, MPI_MIN, comm);
  if (!all_ok) {
    if (rank == 0) std::fprintf(stderr, "stream-copy: allocation of 2 x %zu B failed\n", bytes_per_array);
    return 3;
  }
  g_escape_a = a.get();
  g_escape_c = c.get();

  // First touch by the owning rank (pages land in its NUMA domain), non-trivial values.
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = 1.0 + static_cast<double>((i + static_cast<std::size_t>(rank)) % 1024);
    c[i] = 0.0;
  }

  copy(opt.kernel, a.get(), c.get(), n);  // untimed warm-up

  std::vector<double> times(static_cast<std::size_t>(opt.repeats));
  for (int r = 0; r < opt.repeats; ++r) {
    MPI_Barrier(comm);
    const double t0 = MPI_Wtime();
    copy(opt.kernel, g_escape_a, g_escape_c, n);
    const double dt = MPI_Wtime() - t0;
    MPI_Allreduce(&dt, &times[static_cast<std::size_t>(r)], 1, MPI_DOUBLE, MPI_MAX, comm);
  }

  // Validation: the destination must equal the source everywhere.
  std::size_t bad = 0;
  for (std::size_t i = 0; i < n; ++i) bad += (c[i] != a[i]) ? 1 : 0;
  unsigned long long bad_local = bad, bad_total = 0;
  MPI_Allreduce(&bad_local, &bad_total, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, comm);
  if (bad_total != 0) {
    if (rank == 0) std::fprintf(stderr, "stream-copy: validation FAILED (%llu wrong elements)\n", bad_total);
    return 4;
  }

  const double moved = kBytesPerElement * static_cast<double>(n) * ranks;
  std::vector<double> gbs(times.size());
  for (std::size_t r = 0; r < times.size(); ++r) gbs[r] = moved / times[r] / 1e9;
  const double best = *std::max_element(gbs.begin(), gbs.end());
  const double worst = *std::min_element(gbs.begin(), gbs.end());
  const double med = median(gbs);
  const char* kernel_name = opt.kernel == Kernel::kMemcpy ? "memcpy" : "loop";

  int status = 0;
  if (rank == 0) {
    std::printf("stream-copy (c[i] = a[i], 16 B/element, 1 GB = 1e9 B)\n");
    std::printf("  ranks            : %d (on %d node%s)\n", ranks, nodes, nodes == 1 ? "" : "s");
    std::printf("  array size       : %zu doubles = %.1f MiB per array per rank (2 arrays)\n", n,
                static_cast<double>(bytes_per_array) / (1024.0 * 1024.0));
    std::printf("  kernel           : %s\n", kernel_name);
    std::printf("  repeats          : %d (+1 warm-up)\n", opt.repeats);
    std::printf("  copy GB/s best   : %.2f\n", best);
    std::printf("  copy GB/s median : %.2f\n", med);
    std::printf("  copy GB/s worst  : %.2f\n", worst);
    std::printf("  validation       : ok\n");
    std::fflush(stdout);
    if (!opt.json_path.empty()) {
      std::FILE* f = std::fopen(opt.json_path.c_str(), "w");
      if (!f) {
        std::fprintf(stderr, "stream-copy: cannot write %s: %s\n", opt.json_path.c_str(),
                     std::strerror(errno));
        status = 5;
      } else {
        std::fprintf(f,
                     "{\"ranks\": %d, \"nodes\": %d, \"bytes_per_rank\": %zu, \"elements_per_rank\": %zu, "
                     "\"arrays\": 2, \"bytes_per_element_moved\": 16, \"kernel\": \"%s\", \"repeats\": %d, "
                     "\"copy_gbs_median\": %.6g, \"copy_gbs_best\": %.6g, \"copy_gbs_worst\": %.6g}\n",
                     ranks, nodes, bytes_per_array, n, kernel_name, opt.repeats, med, best, worst);
        if (std::fclose(f) != 0) status = 5;
      }
    }
  }
  MPI_Bcast(&status, 1, MPI_INT, 0, comm);
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  Options opt;
  const int parsed = parse_args(argc, argv, opt, rank == 0);
  int rc = parsed == 1 ? 0 : parsed;
  if (parsed == 0) rc = run(opt, MPI_COMM_WORLD);
  MPI_Finalize();
  return rc;
}
