"""``main()`` helper shared by every node: init, spin, clean shutdown on SIGINT/SIGTERM."""

from __future__ import annotations

from collections.abc import Callable

import rclpy
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node

__all__ = ["spin_node"]


def spin_node(factory: Callable[[], Node], args: list[str] | None = None,
              executor: Executor | None = None) -> None:
    """Create the node from ``factory`` and spin it until shutdown, then destroy it.

    A signal can invalidate the context while a callback is publishing; the resulting ``RCLError``
    is part of shutting down and is not re-raised. Any other error propagates after clean-up.
    """
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        rclpy.spin(node, executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:  # rclpy's RCLError derives from RuntimeError
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
