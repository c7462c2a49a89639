# rotorsweep remote workers on Kubernetes: an Indexed Job whose pods lease points from the lab
# server and exit when it has had no work for 30 s. The token comes from a Secret:
#   kubectl create secret generic rotorsweep-token --from-literal=token=rs_...
#   kubectl apply -f deploy/kubernetes/workers.yaml
apiVersion: batch/v1
kind: Job
metadata:
  name: rotorsweep-workers
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 4
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: worker
          image: rotorsweep:latest
          args: ["worker", "--threads", "2", "--exit-when-idle", "30"]
          env:
            - name: ROTORSWEEP_SERVER
              value: http://rotorsweep.lab.svc:8080
            - name: ROTORSWEEP_TOKEN
              valueFrom:
                secretKeyRef:
                  name: rotorsweep-token
                  key: token
          resources:
            requests: { cpu: "2", memory: 256Mi }
            limits: { cpu: "2", memory: 512Mi }
