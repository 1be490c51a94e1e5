# A rainforge dataset as a Kubernetes Indexed Job: 8 pods, each rendering
# the samples whose id % 8 equals its completion index
# (JOB_COMPLETION_INDEX, which Kubernetes sets; RAINFORGE_SHARDS must equal
# `completions`), into one folder on a volume every pod mounts
# (ReadWriteMany). A pod that fails is retried and skips the samples it
# had finished. When the job is complete, run the merge Job below.
#
#   kubectl create configmap rainforge-specs --from-file=examples/datasets/rain-sweep.ron
#   kubectl apply -f examples/cluster/dataset-job.yaml
#   kubectl wait --for=condition=complete job/rainforge-dataset --timeout=24h
#   kubectl apply -f examples/cluster/dataset-merge.yaml   (the second document, saved alone)
#   kubectl logs -l job-name=rainforge-dataset   (one JSON line per sample)
apiVersion: batch/v1
kind: Job
metadata:
  name: rainforge-dataset
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2
  maxFailedIndexes: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: rainforge
          image: rainforge:latest   # docker build -t rainforge . (push it to your registry)
          args: ["dataset", "/specs/rain-sweep.ron", "--out", "/data/rain-sweep", "--log-json"]
          env:
            - name: RAINFORGE_SHARDS
              value: "8"            # = completions
          resources:
            requests: {cpu: "4", memory: 4Gi}
            limits: {memory: 8Gi}
            # on GPU nodes: nvidia.com/gpu: 1, and NVIDIA_DRIVER_CAPABILITIES=all
          volumeMounts:
            - {name: data, mountPath: /data}
            - {name: specs, mountPath: /specs, readOnly: true}
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: rainforge-datasets   # ReadWriteMany
        - name: specs
          configMap:
            name: rainforge-specs
---
# The merge: one metadata.jsonl per split, sorted by id; it fails naming
# every missing sample id (rerun the dataset job, which renders only those).
apiVersion: batch/v1
kind: Job
metadata:
  name: rainforge-dataset-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: rainforge:latest
          args: ["dataset", "merge", "/data/rain-sweep"]
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: rainforge-datasets
