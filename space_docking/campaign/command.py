"""``space-docking campaign SPEC.yaml --out DIR [--workers N | --scheduler ADDR]``."""
from __future__ import annotations

import sys
from pathlib import Path

from space_docking.errors import ConfigError


def add_arguments(sp) -> None:
    sp.add_argument("spec", help="campaign spec (YAML): scenario, grid and/or monte_carlo, "
                    "metrics, success")
    sp.add_argument("--out", required=True, help="output folder (run again with the same "
                    "folder to resume)")
    where = sp.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, help="worker processes of the "
                       "local cluster (default: one per CPU)")
    where.add_argument("--scheduler", default=None, metavar="ADDR", help="an existing Dask "
                       "scheduler (tcp://HOST:PORT or tls://HOST:PORT) instead of a local "
                       "cluster; its workers need space_docking installed")
    sp.add_argument("--dashboard", nargs="?", const="127.0.0.1:8787", default=None,
                    metavar="HOST:PORT", help="serve the local cluster's dashboard (needs "
                    "bokeh; default address 127.0.0.1:8787; unasked, Dask's status pages are on a "
                    "free port of 127.0.0.1)")
    sp.add_argument("--connect-timeout", type=float, default=10.0, metavar="SECONDS",
                    help="time to reach --scheduler (and find a worker) before giving up "
                    "(default 10)")
    sp.add_argument("--tls-ca-file", default=None, help="TLS: CA certificate of the cluster")
    sp.add_argument("--tls-cert", default=None, help="TLS: this client's certificate")
    sp.add_argument("--tls-key", default=None, help="TLS: this client's private key")
    sp.add_argument("--dds", action="store_true", help="run each case over DDS "
                    "(space-docking launch, nodes as processes, a bag), each on a ROS domain "
                    "of its own; default: in process")
    sp.add_argument("--no-figures", action="store_true", help="write the table only")
    sp.add_argument("--check", action="store_true", help="validate the spec and list the "
                    "cases; run nothing")


def cmd_campaign(args) -> int:
    from space_docking.campaign.spec import read_spec
    spec = read_spec(Path(args.spec))
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers}: expected at least 1")
    if args.dashboard is not None and args.scheduler is not None:
        raise ConfigError("--dashboard: only for the local cluster (a scheduler serves its "
                          "own)")
    if args.dashboard is not None:
        _check_local(args.dashboard)
    if args.check:
        from space_docking.campaign.cases import check_metrics, probe
        check_metrics(spec, probe(spec))
        print(f"{len(spec.cases)} cases of scenario {spec.scenario.name}, varying "
              + (", ".join(spec.parameters) or "nothing"))
        from space_docking.campaign.engine import campaign_hash
        print(f"spec hash {campaign_hash(spec, args.dds)}")
        return 0
    from space_docking.campaign.engine import require_dask, run_campaign, security_from
    require_dask()
    security = security_from(args.tls_ca_file, args.tls_cert, args.tls_key)
    out = Path(args.out)
    summary = run_campaign(spec, out, workers=args.workers, scheduler=args.scheduler,
                           dashboard=args.dashboard, security=security,
                           connect_timeout=args.connect_timeout, dds=args.dds)
    counts = ", ".join(f"{v} {k}" for k, v in sorted(summary.outcomes.items()))
    print(f"campaign: {summary.cases} cases ({counts}); ran {summary.ran} in "
          f"{summary.wall_time:.1f} s")
    if not args.no_figures:
        try:
            from space_docking.campaign.figures import campaign_figures
        except ImportError:
            figs = []
        else:
            figs = campaign_figures(summary.rows, spec, out)
        if figs:
            print(f"wrote {len(figs)} figures in {out}")
    print(f"wrote {out / 'results.csv'} and {out / 'results.json'}")
    sys.stdout.flush()
    return 0


def _check_local(addr: str) -> None:
    host = addr.rsplit(":", 1)[0] if ":" in addr else addr
    if host in ("", "0.0.0.0", "::", "*"):
        raise ConfigError(f"--dashboard {addr}: expected HOST:PORT with an explicit host "
                          "(127.0.0.1 keeps it on this machine)")
