// monoscope-cli assign: solve a linear assignment problem given as a text cost matrix.
#include <cmath>
#include <cstdio>
#include <iostream>

#include "cli.h"
#include "monoscope/assignment.h"
#include "monoscope/error.h"

namespace monoscope::cli {
namespace {

int runAssign(const Args& a) {
  const std::string path = a.positionals().at(0);
  const CostMatrix c = readCostMatrixText(path);
  AssignmentOptions o;
  if (a.has("row-unmatched")) {
    o.row_unmatched_cost = a.number("row-unmatched");
  }
  if (a.has("col-unmatched")) {
    o.col_unmatched_cost = a.number("col-unmatched");
  }
  const AssignmentResult r = solveAssignment(c, o);
  std::printf("%.15g\n", r.total_cost);
  for (const auto& [i, j] : r.pairs()) std::printf("%d %d\n", i, j);
  if (r.unmatched_must_match > 0)
    std::fprintf(stderr,
                 "note: %d rows/columns left unmatched (forbidden pairs or a non-square matrix); "
                 "the pairs printed are a maximum matching of minimum cost\n",
                 r.unmatched_must_match);
  return std::fflush(stdout) == 0 ? 0 : 1;
}

Command makeCommand() {
  Command c;
  c.name = "assign";
  c.summary = "solve an assignment problem (Hungarian method) on a text cost matrix";
  c.usage = "monoscope-cli assign FILE [--row-unmatched COST] [--col-unmatched COST]";
  c.details =
      "FILE: whitespace-separated costs, one matrix row per line, 'inf' for a forbidden pair;\n"
      "blank lines and lines starting with '#' are skipped. Prints the total cost on the first\n"
      "line, then one 'row col' pair per line (0-based, increasing rows). Without unmatched\n"
      "costs it finds min(rows, cols) pairs of minimum total cost (a maximum matching of\n"
      "minimum cost when forbidden pairs make that impossible). With --row-unmatched /\n"
      "--col-unmatched, leaving a row / column unmatched costs that much instead, and the total\n"
      "includes those costs. A malformed file gives an error naming file and line.";
  c.options = {{"row-unmatched", 1, false, "COST", "cost of leaving a row unmatched (default: inf)"},
               {"col-unmatched", 1, false, "COST", "cost of leaving a column unmatched (default: inf)"}};
  c.minPositionals = 1;
  c.maxPositionals = 1;
  c.run = runAssign;
  return c;
}

const Registrar reg{makeCommand()};

}  // namespace
}  // namespace monoscope::cli
