#!/usr/bin/env python3
"""Reads an OMPL benchmark .log the way ompl_benchmark_statistics.py does and loads it into an
in-memory SQLite database (stdlib only), so a test can check armkit's writer against the parser's
expectations: which lines are required, which tokens it looks at, how run rows are split and which
column names SQLite must accept. Prints a short summary; exits non-zero on the first problem.

This is an independent re-implementation for testing, not the OMPL script."""

import sqlite3
import sys


class Reader:
    def __init__(self, path):
        with open(path, "r", encoding="utf-8") as f:
            self.lines = f.read().split("\n")
        self.pos = 0

    def peek(self):
        return self.lines[self.pos] if self.pos < len(self.lines) else ""

    def next(self):
        line = self.peek()
        self.pos += 1
        return line

    def matches(self, checks):
        """checks: {token index: expected token}; the parser's test for an (optional) line."""
        tokens = self.peek().split()
        return all(-len(tokens) <= i < len(tokens) and tokens[i] == t for i, t in checks.items())

    def value(self, what, index, checks, required=True):
        if not self.matches(checks):
            if required:
                raise ValueError("line %d: cannot read %s from %r" % (self.pos + 1, what, self.peek()))
            return None
        return self.next().split()[index]

    def block(self, required):
        if not self.peek().startswith("<<<|"):
            if required:
                raise ValueError("line %d: expected <<<|" % (self.pos + 1))
            return None
        self.next()
        text = ""
        while not self.peek().startswith("|>>>"):
            if self.pos >= len(self.lines):
                raise ValueError("missing |>>>")
            text += self.next() + "\n"
        self.next()
        return text


def main(path):
    r = Reader(path)
    db = sqlite3.connect(":memory:")
    db.executescript(
        """CREATE TABLE experiments (id INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT,
           totaltime REAL, timelimit REAL, memorylimit REAL, runcount INTEGER, version TEXT,
           hostname TEXT, cpuinfo TEXT, date TEXT, seed TEXT, setup TEXT);
           CREATE TABLE enums (name TEXT, value INTEGER, description TEXT);
           CREATE TABLE runs (id INTEGER PRIMARY KEY AUTOINCREMENT, experimentid INTEGER,
           plannerid INTEGER);
           CREATE TABLE progress (runid INTEGER, time REAL, PRIMARY KEY (runid, time));""")

    version = None
    if r.matches({1: "version"}):
        tokens = r.next().split()
        version = tokens[0] + " " + tokens[-1]
    name = r.value("experiment name", -1, {0: "Experiment"})
    nparams = int(r.value("experiment properties", 0, {-2: "experiment", -1: "properties"},
                          required=False) or 0)
    params = {}
    for _ in range(nparams):
        left, value = r.next().strip().split(" = ")
        words = left.split(" ")
        params["".join(words[:-1]).replace("-", "_")] = (value, words[-1])
    for col, (_, ctype) in params.items():
        db.execute("ALTER TABLE experiments ADD %s %s" % (col, ctype))
    host = r.value("host", -1, {0: "Running"})
    if not r.peek().startswith("Starting"):
        raise ValueError("expected Starting at")
    date = " ".join(r.next().split()[2:])
    setup = r.block(required=True)
    cpu = r.block(required=False)
    seed = r.value("seed", 0, {-2: "random", -1: "seed"})
    timelimit = float(r.value("time limit", 0, {-3: "seconds", -2: "per", -1: "run"}))
    memlimit = float(r.value("memory limit", 0, {-3: "MB", -2: "per", -1: "run"}))
    runcount = int(r.value("run count", 0, {-3: "runs", -2: "per", -1: "planner"}, False) or -1)
    total = float(r.value("total time", 0, {-3: "collect", -2: "the", -1: "data"}))
    nenums = int(r.value("enum count", 0, {-2: "enum"}, required=False) or 0)
    for _ in range(nenums):
        parts = r.next().split("|")
        for i, desc in enumerate(parts[1:]):
            db.execute("INSERT INTO enums VALUES (?,?,?)", (parts[0], i, desc))
    cols = ["name", "totaltime", "timelimit", "memorylimit", "runcount", "version", "hostname",
            "cpuinfo", "date", "seed", "setup"] + list(params)
    vals = [name, total, timelimit, memlimit, runcount, version, host, cpu, date, seed, setup]
    vals += [v for v, _ in params.values()]
    exp_id = db.execute("INSERT INTO experiments (%s) VALUES (%s)"
                        % (",".join(cols), ",".join("?" * len(vals))), vals).lastrowid

    nplanners = int(r.value("planner count", 0, {-1: "planners"}))
    nruns_total = 0
    nsamples = 0
    for planner_id in range(1, nplanners + 1):
        r.next()  # planner name
        for _ in range(int(r.next().split()[0])):
            r.next()  # common property
        existing = [c[1] for c in db.execute("PRAGMA table_info(runs)")]
        names = ["experimentid", "plannerid"]
        for _ in range(int(r.next().split()[0])):
            field = r.next().split()
            col = "_".join(field[:-1])
            if col not in existing:
                db.execute("ALTER TABLE runs ADD %s %s" % (col, field[-1]))
                existing.append(col)
            names.append(col)
        sql = "INSERT INTO runs (%s) VALUES (%s)" % (",".join(names), ",".join("?" * len(names)))
        run_ids = []
        for _ in range(int(r.next().split()[0])):
            row = [None if x in ("", "nan", "inf") else x for x in r.next().split("; ")[:-1]]
            if len(row) != len(names) - 2:
                raise ValueError("line %d: %d values for %d properties"
                                 % (r.pos, len(row), len(names) - 2))
            run_ids.append(db.execute(sql, [exp_id, planner_id] + row).lastrowid)
        nruns_total += len(run_ids)
        line = r.next().strip()
        if line != ".":
            existing = [c[1] for c in db.execute("PRAGMA table_info(progress)")]
            names = ["runid"]
            for _ in range(int(line.split()[0])):
                field = r.next().split()
                col = "_".join(field[:-1])
                if col not in existing:
                    db.execute("ALTER TABLE progress ADD %s %s" % (col, field[-1]))
                names.append(col)
            sql = "INSERT INTO progress (%s) VALUES (%s)" % (",".join(names),
                                                             ",".join("?" * len(names)))
            for j in range(int(r.next().split()[0])):
                for sample in r.next().split(";")[:-1]:
                    row = [None if x in ("", "nan", "inf") else x for x in sample.split(",")[:-1]]
                    db.execute(sql, [run_ids[j]] + row)
                    nsamples += 1
            if r.next().strip() != ".":
                raise ValueError("line %d: expected '.' after progress data" % r.pos)
    if any(line.strip() for line in r.lines[r.pos:]):
        raise ValueError("line %d: unexpected text after the last planner" % (r.pos + 1))

    nulls = db.execute("SELECT count(*) FROM runs WHERE plannerid = 1 AND solution_length IS NULL").fetchone()[0] \
        if "solution_length" in [c[1] for c in db.execute("PRAGMA table_info(runs)")] else 0
    print("version=%s experiment=%s host=%s planners=%d runs=%d samples=%d enums=%d "
          "params=%d null_lengths=%d"
          % (version, name, host, nplanners, nruns_total, nsamples,
             db.execute("SELECT count(*) FROM enums").fetchone()[0], len(params), nulls))


if __name__ == "__main__":
    try:
        main(sys.argv[1])
    except Exception as exc:  # report any failure as a non-zero exit
        print("error: %s" % exc)
        sys.exit(1)
