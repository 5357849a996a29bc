# The Fast DDS Discovery Server: every role finds the others through it (UDP
# 11811), so the cluster network needs no multicast.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: cbtrl-discovery
  labels: {app.kubernetes.io/name: cbtrl, app.kubernetes.io/component: discovery}
spec:
  replicas: 1
  selector:
    matchLabels: {app.kubernetes.io/component: discovery}
  template:
    metadata:
      labels: {app.kubernetes.io/name: cbtrl, app.kubernetes.io/component: discovery}
    spec:
      containers:
        - name: discovery
          image: cbtrl:latest
          args: [discovery-server]
          ports: [{containerPort: 11811, protocol: UDP}]
          resources:
            requests: {cpu: 50m, memory: 64Mi}
            limits: {memory: 256Mi}
---
apiVersion: v1
kind: Service
metadata:
  name: cbtrl-discovery
  labels: {app.kubernetes.io/name: cbtrl}
spec:
  selector: {app.kubernetes.io/component: discovery}
  ports: [{name: discovery, port: 11811, targetPort: 11811, protocol: UDP}]
