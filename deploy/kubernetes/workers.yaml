# rotorsweep remote workers on Kubernetes: an Indexed Job whose pods lease points from the lab
# server and exit when it has had no work for 30 s. The token comes from a Secret:
#   kubectl create secret generic rotorsweep-token --from-literal=token=rs_...
#   kubectl apply -f deploy/kubernetes/workers.yaml
# Each pod is one worker of 2 CPUs (--threads matches the CPU request and limit, so that the
# compute threads are not throttled). On eviction or `kubectl delete`, the pod's SIGTERM gives
# its leases back at once; the grace period only has to cover that.
# tests/deploy.rs parses every document of this folder and checks the fields a worker needs.
apiVersion: batch/v1
kind: Job
metadata:
  name: rotorsweep-workers
  labels:
    app.kubernetes.io/name: rotorsweep-worker
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 4
  template:
    metadata:
      labels:
        app.kubernetes.io/name: rotorsweep-worker
    spec:
      restartPolicy: OnFailure
      terminationGracePeriodSeconds: 10
      containers:
        - name: worker
          image: rotorsweep:latest
          command: ["/usr/local/bin/rotorsweep", "worker", "--threads", "2", "--exit-when-idle", "30"]
          env:
            - name: ROTORSWEEP_SERVER
              value: http://rotorsweep.lab.svc:8080
            - name: ROTORSWEEP_TOKEN
              valueFrom:
                secretKeyRef:
                  name: rotorsweep-token
                  key: token
            # The worker's name in the server's records: the pod's.
            - name: ROTORSWEEP_WORKER_NAME
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
          resources:
            requests: { cpu: "2", memory: 256Mi }
            limits: { cpu: "2", memory: 512Mi }
