# UNTESTED EXAMPLE: armbench-server replicas on Kubernetes behind a headless Service, for
# `armbench study SPEC --server armbench.default.svc.cluster.local:50051`. The headless Service
# (clusterIP: None) makes the DNS name resolve to every ready pod, and the client's round_robin
# load balancing sends each Sweep call to the next one. It has not been run against a cluster;
# adapt the image, the namespace and the resources to yours.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: armbench
  labels: {app: armbench}
spec:
  replicas: 4
  selector:
    matchLabels: {app: armbench}
  template:
    metadata:
      labels: {app: armbench}
    spec:
      terminationGracePeriodSeconds: 30
      containers:
        - name: armbench-server
          image: armbench-server:0.1.0   # an image with build/server/armbench-server
          args: ["--listen", "0.0.0.0:50051", "--workers", "1", "--max-queue", "4",
                 "--grace-period", "20"]
          ports:
            - {name: grpc, containerPort: 50051}
          resources:
            requests: {cpu: "1", memory: 256Mi}
            limits: {cpu: "1", memory: 1Gi}
          # The standard gRPC health service is on (NOT_SERVING while draining).
          readinessProbe:
            grpc: {port: 50051}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 50051}
            periodSeconds: 20
---
apiVersion: v1
kind: Service
metadata:
  name: armbench
spec:
  clusterIP: None        # headless: DNS returns the pods' addresses, not one virtual IP
  selector: {app: armbench}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
