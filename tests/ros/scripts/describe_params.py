"""What `ros2 param describe NODE NAME...` shows, through the node's describe_parameters service.

usage: describe_params.py NODE NAME...

NODE is the node's full name (e.g. /vessel1/hook_load_estimator). Waits up to 60 s for the
service; prints one JSON object: name -> {description, read_only, type, ranges}.
"""
import json
import sys

from rcl_interfaces.srv import DescribeParameters
from rclpy.executors import SingleThreadedExecutor

from hoist_estimator.ros.session import own_node


def main():
    node_name, names = sys.argv[1], sys.argv[2:]
    with own_node("hoist_param_describer") as n:
        client = n.create_client(DescribeParameters, f"{node_name}/describe_parameters")
        if not client.wait_for_service(timeout_sec=60.0):
            print(json.dumps({"error": "no service"}), flush=True)
            return
        ex = SingleThreadedExecutor(context=n.context)
        ex.add_node(n)
        future = client.call_async(DescribeParameters.Request(names=names))
        ex.spin_until_future_complete(future, timeout_sec=30.0)
        out = {}
        for d in future.result().descriptors:
            out[d.name] = {
                "description": d.description, "read_only": d.read_only, "type": d.type,
                "additional_constraints": d.additional_constraints,
                "float_range": [[r.from_value, r.to_value] for r in d.floating_point_range],
                "int_range": [[r.from_value, r.to_value] for r in d.integer_range]}
        print(json.dumps(out), flush=True)
        client.destroy()


if __name__ == "__main__":
    main()
