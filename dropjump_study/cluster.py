"""The one home of the Dask client set-up of the studies: a LocalCluster of N single-threaded
worker processes, or an existing cluster's scheduler."""

from contextlib import contextmanager


def add_arguments(parser, required):
    """--local-workers N | --scheduler ADDRESS, mutually exclusive."""
    where = parser.add_mutually_exclusive_group(required=required)
    where.add_argument("--local-workers", type=int, metavar="N",
                       help="start a LocalCluster of N single-threaded worker processes")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="an existing cluster's scheduler, e.g. tcp://HOST:8786 (its "
                            "workers need the binary and the FMUs at the same paths, and "
                            "dropjump_study importable, e.g. PYTHONPATH=the checkout)")


def check_arguments(parser, args):
    if args.local_workers is not None and args.local_workers < 1:
        parser.error(f"--local-workers {args.local_workers}: at least 1")


@contextmanager
def client(local_workers=None, scheduler=None):
    """A dask.distributed Client, closed (with its LocalCluster) on leaving."""
    from dask.distributed import Client, LocalCluster

    if scheduler:
        c, cluster = Client(scheduler), None
    else:
        cluster = LocalCluster(n_workers=local_workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        c = Client(cluster)
    try:
        yield c
    finally:
        c.close()
        if cluster is not None:
            cluster.close()
