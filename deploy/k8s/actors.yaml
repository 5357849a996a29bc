# The actors: as many as replicas (keep the ConfigMap's `actors` equal). Each is
# named after its pod and seeded from that name (CBTRL_ACTOR_FROM_HOSTNAME). They
# need no volume: their reports go to the learner over DDS. Actors that join late
# or leave do not stop the run; the learner's stall limit is the guard. Delete
# the Deployment when the learner's pod has completed.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: cbtrl-actor
  labels: {app.kubernetes.io/name: cbtrl, app.kubernetes.io/component: actor}
spec:
  replicas: 3
  selector:
    matchLabels: {app.kubernetes.io/component: actor}
  template:
    metadata:
      labels: {app.kubernetes.io/name: cbtrl, app.kubernetes.io/component: actor}
    spec:
      containers:
        - name: actor
          image: cbtrl:latest
          args: [actor, --config, /etc/cbtrl/run.yaml, --run-dir, /tmp/run, --network, udp]
          env:
            - {name: CBTRL_ACTOR_FROM_HOSTNAME, value: "1"}
            - {name: CBTRL_RUN_ID, valueFrom: {configMapKeyRef: {name: cbtrl-run, key: run-id}}}
            - {name: CBTRL_ACTORS, valueFrom: {configMapKeyRef: {name: cbtrl-run, key: actors}}}
            - {name: CBTRL_DOMAIN, valueFrom: {configMapKeyRef: {name: cbtrl-run, key: domain}}}
            - {name: CBTRL_DISCOVERY_SERVER, valueFrom: {configMapKeyRef: {name: cbtrl-run, key: discovery-server}}}
          resources:
            requests: {cpu: "1", memory: 512Mi}
            limits: {memory: 1Gi}
          volumeMounts:
            - {name: config, mountPath: /etc/cbtrl, readOnly: true}
      volumes:
        - name: config
          configMap: {name: cbtrl-run}
