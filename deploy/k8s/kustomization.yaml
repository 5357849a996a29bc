# kubectl apply -k deploy/k8s   (docs/deploy.md)
resources: [config.yaml, discovery.yaml, learner.yaml, feasibility.yaml, actors.yaml]
