"""armbench.v1: the API's messages (armbench_pb2) and gRPC stubs (armbench_pb2_grpc), generated
from proto/armbench/v1/armbench.proto at build time and placed here by client/python's build."""
