"""The service's Prometheus metrics (``GET /metrics``, text format, prometheus_client).

``strongarm_requests_total{route,status}``, ``strongarm_request_seconds{route}`` (a
histogram of the time from admission to answer), ``strongarm_queue_length``,
``strongarm_busy_workers``, ``strongarm_world_cache_total{result="hit"|"miss"}``,
``strongarm_replayed_total`` (answers sent again for a retried id) and
``strongarm_workers_replaced_total``.
"""

from __future__ import annotations

from prometheus_client import (
    CONTENT_TYPE_LATEST,  # noqa: F401 - the routes' media type
    CollectorRegistry,
    Counter,
    Gauge,
    Histogram,
    generate_latest,
)

BUCKETS = (0.01, 0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 30.0, 60.0, 120.0)


class Metrics:
    """One registry per server (tests start several in one process)."""

    def __init__(self, pool):
        self.registry = r = CollectorRegistry()
        self.requests = Counter("strongarm_requests", "Requests answered, by route and "
                                "HTTP status", ["route", "status"], registry=r)
        self.seconds = Histogram("strongarm_request_seconds", "Seconds from admission to "
                                 "answer, by route", ["route"], buckets=BUCKETS, registry=r)
        self.cache = Counter("strongarm_world_cache", "Jobs whose world the worker held "
                             "(hit) or built (miss)", ["result"], registry=r)
        self.replayed = Counter("strongarm_replayed", "Answers sent again for a retried "
                                "request id", registry=r)
        Gauge("strongarm_queue_length", "Requests waiting for a worker",
              registry=r).set_function(lambda: len(pool.waiting))
        Gauge("strongarm_busy_workers", "Workers computing",
              registry=r).set_function(lambda: pool.busy)
        Gauge("strongarm_workers_replaced_total", "Workers replaced after dying, a time "
              "limit or a cancel", registry=r).set_function(lambda: pool.replaced)

    def text(self) -> bytes:
        """The registry in Prometheus' text format."""
        return generate_latest(self.registry)
