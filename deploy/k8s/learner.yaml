# The learner: its run directory on a PersistentVolumeClaim of its own.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: cbtrl-learner-runs
  labels: {app.kubernetes.io/name: cbtrl}
spec:
  accessModes: [ReadWriteOnce]
  resources: {requests: {storage: 1Gi}}
---
# A Pod, not a Deployment: it ends when the run ends (OnFailure restarts it if it dies).
apiVersion: v1
kind: Pod
metadata:
  name: cbtrl-learner
  labels: {app.kubernetes.io/name: cbtrl, app.kubernetes.io/component: learner}
spec:
  restartPolicy: OnFailure
  securityContext: {fsGroup: 10001}
  containers:
    - name: learner
      image: cbtrl:latest
      args: [learner, --config, /etc/cbtrl/run.yaml, --run-dir, /runs/run, --network, udp, --stall-timeout, '600']
      env:
        - {name: CBTRL_RUN_ID, valueFrom: {configMapKeyRef: {name: cbtrl-run, key: run-id}}}
        - {name: CBTRL_ACTORS, valueFrom: {configMapKeyRef: {name: cbtrl-run, key: actors}}}
        - {name: CBTRL_DOMAIN, valueFrom: {configMapKeyRef: {name: cbtrl-run, key: domain}}}
        - {name: CBTRL_DISCOVERY_SERVER, valueFrom: {configMapKeyRef: {name: cbtrl-run, key: discovery-server}}}
      resources:
        requests: {cpu: "1", memory: 1Gi}
        limits: {memory: 2Gi}
      volumeMounts:
        - {name: runs, mountPath: /runs}
        - {name: config, mountPath: /etc/cbtrl, readOnly: true}
  volumes:
    - name: runs
      persistentVolumeClaim: {claimName: cbtrl-learner-runs}
    - name: config
      configMap: {name: cbtrl-run}
