# kubectl apply -k deploy/k8s/   (or: kubectl kustomize deploy/k8s/ to see it)
# Set the image you pushed with `kustomize edit set image` or here:
#   images:
#     - name: registry.example.invalid/gaitpredict/gaitpredictd
#       newName: <your registry>/gaitpredictd
#       newTag: <tag>
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - deployment.yaml
  - service.yaml
  - poddisruptionbudget.yaml
