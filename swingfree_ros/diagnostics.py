"""The nodes' health on ``/diagnostics`` (diagnostic_msgs/DiagnosticArray), where
rqt_robot_monitor, Foxglove's diagnostics panels and diagnostic_aggregator look for it.

As diagnostic_updater names them, each status is ``<node>: <component>``; the node is its
fully qualified name without the leading slash (``quad1/swingfree_planner``), so that
planners in two namespaces stay apart on the one topic, and the hardware id is the
namespace (``quad1``; ``none`` at the root).
"""

from __future__ import annotations

import threading

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from swingfree_core.flight.health import Check

__all__ = ['DIAGNOSTICS_TOPIC', 'DiagnosticsPublisher']

DIAGNOSTICS_TOPIC = '/diagnostics'


class DiagnosticsPublisher:
    """Publishes a node's health as one DiagnosticArray per report: ``health`` turns each
    report (the heartbeat's or ``bridge/status``'s JSON object) into :class:`Check`
    verdicts (:class:`~swingfree_core.flight.health.PlannerHealth`, ``BridgeHealth``)."""

    def __init__(self, node, health) -> None:
        self.node, self.health = node, health
        self._lock = threading.Lock()  # a bridge reports from its timer and its watchdog
        self.prefix = node.get_fully_qualified_name().lstrip('/')
        self.hardware_id = node.get_namespace().strip('/') or 'none'
        self.publisher = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)

    def report(self, report: dict) -> DiagnosticArray:
        """Publish the verdicts on ``report``; returns the message."""
        with self._lock:
            return self.publish(self.health.checks(report))

    def publish(self, checks: list[Check]) -> DiagnosticArray:
        msg = DiagnosticArray()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.status = [DiagnosticStatus(
            level=bytes([check.level]), name=f'{self.prefix}: {check.name}',
            message=check.message, hardware_id=self.hardware_id,
            values=[KeyValue(key=key, value=value) for key, value in check.values.items()])
            for check in checks]
        self.publisher.publish(msg)
        return msg
